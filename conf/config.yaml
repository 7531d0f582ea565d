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

# The results folder's name under results_dir; null derives it from the study, or from the
# load case and sweep ("<load.label>-<sweep.label>").
name: null
# Where results land: absolute, or relative to the project root (never to a Hydra folder).
results_dir: results
# Reference mass M of m/M and P/(M g0): virtual (M = a, the paper's choice) or displacement.
mass_reference: virtual
# Keep time series for the top-level experiment; null keeps them when the sweep has no axis.
timeseries: null

report:
  # Which maximum the sweep plots use: overall (contact and free phase) or contact.
  peak_window: overall
  dpi: 150

# Hydra writes nothing into the project: the run log and the resolved config go to the study
# folder (pipeline/run.py), and Hydra's own scratch directories to the system's temp folder.
hydra:
  output_subdir: null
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
