# shipstudy: the composed configuration. Every value can be overridden on the command line,
# e.g. `python -m pipeline.run sweep=speed load.m=20` (see the README).
defaults:
  - base_config          # the schema (pipeline/schema.py): unknown keys and wrong types fail
  - ship: bhattacharyya_9_1
  - load: paper_case
  - sweep: none
  - study: null          # a study (study=paper) replaces the top-level load and sweep
  - solver: default
  - runner: local
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none
  - _self_

# The top-level keys and their defaults are the schema's (pipeline/schema.py, Config), not
# repeated here: name (null: from the study, or "<load.label>-<sweep.label>", with a digest
# when the config differs from what those options compose to; see the README), results_dir
# (results: relative to the project root in a checkout, to the current directory for an
# installed package), mass_reference (virtual or displacement), timeseries (null: kept when
# the sweep has no axis), report.peak_window (overall or contact), report.dpi (150).

# Hydra writes nothing into the project: the run log and the resolved config go to the study
# folder (pipeline/run.py), and Hydra's own scratch directories to the system's temp folder.
hydra:
  help:
    app_name: shipstudy    # `shipstudy-run --help`, `shipstudy-report --help`
  output_subdir: null
  callbacks:
    # once every job of a multirun is done: remove what an earlier run of the same name left
    # in its folder that this multirun did not write (job folders, index, a single run's files)
    stale_jobs:
      _target_: pipeline.housekeeping.StaleJobs
  job:
    chdir: false
    config:
      override_dirname:
        # a multirun job's subfolder is named by its overrides, less these run-wide ones
        exclude_keys: [results_dir, name, study, runner, runner.n_jobs, runner.backend,
                       runner.chunk_size, runner.cache, runner.progress, runner.address,
                       runner.max_cases, report.peak_window, report.dpi]
  run:
    dir: ${oc.env:TMPDIR,/tmp}/shipstudy-hydra/run
  sweep:
    dir: ${oc.env:TMPDIR,/tmp}/shipstudy-hydra/multirun
    subdir: ${hydra.job.num}
