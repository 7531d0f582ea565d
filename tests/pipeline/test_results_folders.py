"""One results folder per configuration: the default name, reruns, replaced studies, and a
report that refuses files of two runs."""

from __future__ import annotations

import functools
import re
import shlex
import shutil

import pyarrow.dataset as ds
import pyarrow.parquet as pq
import pytest
from omegaconf import DictConfig

from pipeline import compose, naming
from pipeline.config import PROJECT_ROOT
from pipeline.naming import config_digest
from pipeline.report import MixedRunsError, build_report
from pipeline.report.data import summary_digest
from pipeline.run import run_study
from tests.pipeline.conftest import cli, compose_cfg, run_cli, spec_for


def _readme_runs() -> list[list[str]]:
    """The ``python -m pipeline.run ...`` examples of the README (single runs, no ``-m``)."""
    text = (PROJECT_ROOT / "README.md").read_text()
    runs = []
    for line in re.findall(r"^python -m pipeline\.run(.*)$", text, re.M):
        args = shlex.split(line.split("#")[0]) if "#" in line else shlex.split(line)
        if "[overrides]" in line or "-m" in args:
            continue
        runs.append(args)
    return runs


@functools.cache
def _composed(args: tuple[str, ...]) -> DictConfig:
    """``compose_cfg(args)``, once per process: the README's examples are composed by two
    tests of this file (one xdist worker: ``--dist loadfile``). Read it, never change it."""
    return compose_cfg(list(args))


def _run_id(path) -> str:
    return pq.read_schema(path).metadata[b"shipstudy.run_id"].decode()


@pytest.mark.slow
def test_the_readme_examples_get_one_folder_per_configuration():
    runs = _readme_runs()
    assert len(runs) >= 10
    cfgs = [_composed(tuple(args)) for args in runs]
    for i, (a, ca) in enumerate(zip(runs, cfgs, strict=True)):
        for b, cb in zip(runs[i + 1 :], cfgs[i + 1 :], strict=True):
            same_config = config_digest(ca) == config_digest(cb)
            assert (ca.name == cb.name) == same_config, (a, ca.name, b, cb.name)
    names = {tuple(a): c.name for a, c in zip(runs, cfgs, strict=True)}
    assert names[()] == "paper_case-single"  # the plain defaults keep their readable names
    assert names[("load=heavy_fast",)] == "heavy_fast-single"
    assert names[("study=carrier",)] == "carrier"
    assert compose_cfg(["study=paper"]).name == "paper"  # make study's folder


#: A README example's ranges are run with at most this many points: what is checked is that
#: each example composes, runs with every case ok and lands in a folder of its own (a range of
#: 2,000 speeds solves like one of 4; the full sizes cost the suite about a minute).
COARSE = 4


def _coarse(args: list[str]) -> list[str]:
    """Overrides that cut every ``{start, stop, num}`` range of the example's sweeps (the
    top-level sweep and each experiment's) to at most :data:`COARSE` points."""
    cfg = _composed(tuple(args))
    sweeps = [("sweep", cfg.sweep)]
    if cfg.study is not None:
        experiments = cfg.study.experiments.items()
        sweeps = [(f"study.experiments.{n}.sweep", e.sweep) for n, e in experiments]
    out = []
    for prefix, sweep in sweeps:
        for key, value in sweep.items():
            if isinstance(value, DictConfig) and set(value) == {"start", "stop", "num"}:
                if value.num > COARSE:
                    out.append(f"{prefix}.{key}.num={COARSE}")
    return out


@pytest.mark.slow
def test_coarse_cuts_every_range_and_only_ranges():
    assert _coarse(["name=fine", "sweep.v0={start:0.5,stop:60,num:2000}"]) == [
        f"sweep.v0.num={COARSE}"
    ]
    assert _coarse(["sweep.v0=[5,10,20]"]) == []
    paper = _coarse(["study=paper"])
    assert f"study.experiments.speed_sweep.sweep.v0_norm.num={COARSE}" in paper
    assert f"study.experiments.speed_mass_ratio_map.sweep.mass_ratio.num={COARSE}" in paper


@pytest.mark.slow  # every single-run example of the README, its ranges coarse: ~20 s
def test_every_readme_run_example_runs_as_written(tmp_path):
    """Each ``python -m pipeline.run ...`` line of the README, its overrides as written (ranges
    cut to :data:`COARSE` points), in process (the command line's own path,
    :func:`pipeline.run.execute`; the CLI itself is run by the tests of the examples' kinds)
    into one results_dir, as in a checkout: exit 0, every case ok, each in the folder its name
    predicts and none in another's (the Dask example on a local cluster,
    ``runner.address=null``, as the README offers, of one worker: a Dask worker process costs
    ~2 CPU-s to start, and the runner's key does not name the folder). The folders of the
    examples as written are those of
    :func:`test_the_readme_examples_get_one_folder_per_configuration`."""
    from pipeline.run import execute

    runs = _readme_runs()
    assert len(runs) >= 14
    folders = set()
    for args in runs:
        if "runner.address=tcp://scheduler:8786" in args:
            args = [a.replace("tcp://scheduler:8786", "null") for a in args] + ["runner.n_jobs=1"]
        args += _coarse(args)
        spec = spec_for([*args, f"results_dir={tmp_path}", "runner.progress=false"])
        assert execute(spec) == 0, args
        assert spec.folder == tmp_path / compose_cfg(args).name and spec.folder not in folders
        folders.add(spec.folder)
        status = pq.read_table(spec.folder / "summary.parquet", columns=["status"]).column(0)
        assert set(status.to_pylist()) == {"ok"}, args
    assert len(folders) == len(runs)


@pytest.mark.slow
def test_the_remembered_reference_config_follows_an_edited_config_file(tmp_path, monkeypatch):
    """The name compares the config with what its study, load and sweep options alone compose
    to; that reference is remembered between compositions, and composed again once a file of
    the tree changes (an edited default must not give the plain defaults a digest)."""
    tree = tmp_path / "conf"
    shutil.copytree(PROJECT_ROOT / "conf", tree)
    monkeypatch.setattr(compose, "CONFIG_PATH", str(tree))
    monkeypatch.setattr(naming, "CONFIG_PATH", str(tree))
    assert naming.compose_named([]).name == "paper_case-single"
    hits = naming._tree_reference.cache_info().hits
    assert naming.compose_named([]).name == "paper_case-single"
    assert naming._tree_reference.cache_info().hits == hits + 1  # remembered
    ship = tree / "ship" / "bhattacharyya_9_1.yaml"
    ship.write_text(ship.read_text().replace("C: 48306.24", "C: 60000.0"))
    cfg = naming.compose_named([])
    assert cfg.ship.C == 60000.0 and cfg.name == "paper_case-single"  # composed again
    assert naming.compose_named(["ship.C=48306.24"]).name.startswith("paper_case-single-")


@pytest.mark.slow
def test_overrides_that_do_not_change_results_keep_the_folder(tmp_path):
    plain = compose_cfg(["study=paper"]).name
    assert plain == "paper"
    same = ["study=paper", "runner.n_jobs=1", "runner.chunk_size=64", "report.dpi=300",
            f"results_dir={tmp_path}", "report.peak_window=contact"]  # fmt: skip
    assert compose_cfg(same).name == plain
    default_c = compose_cfg([]).ship.C
    assert compose_cfg(["study=paper", f"ship.C={default_c}"]).name == plain  # no change
    stiffer = compose_cfg(["study=paper", "ship.C=60000"]).name
    assert stiffer.startswith("paper-") and stiffer != plain
    assert compose_cfg(["study=paper", "ship.C=60000.0"]).name == stiffer  # values, not text
    assert compose_cfg(["study=paper", "ship=bhattacharyya_9_1_si"]).name != plain
    assert compose_cfg(["name=mine", "ship.C=60000"]).name == "mine"  # a name is kept


@pytest.mark.slow
def test_two_readme_examples_in_a_row_land_in_two_folders_and_a_rerun_reuses_one(tmp_path):
    """Two runs by the command line's ``main()`` in this process (:func:`tests.pipeline.
    conftest.cli`; the single run's command line in a process of its own:
    tests/test_end_to_end.py, the reliability tests), then the first again through the
    compose API."""
    first = ["load=carrier_launch", f"results_dir={tmp_path}", "runner.progress=false"]
    second = [*first, "load.loads.0.a=35", "solver.theta_term=true"]
    for args in (first, second):
        proc = cli(args)
        assert proc.returncode == 0, proc.stderr
    folders = sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith("."))
    assert len(folders) == 2 and folders[0] == "carrier_launch-single", folders
    assert folders[1].startswith("carrier_launch-single-")
    a = pq.read_table(tmp_path / folders[0] / "summary.parquet").to_pandas()
    b = pq.read_table(tmp_path / folders[1] / "summary.parquet").to_pandas()
    assert a["z_max_norm"].tolist() != b["z_max_norm"].tolist()  # two studies, both kept
    # the first again, composed in process: the compose API names the folder as the command
    # line did, and its cases come from the cache
    from pipeline.run import execute

    again = spec_for(first)
    assert again.folder == tmp_path / folders[0] and execute(again) == 0
    assert "(0 solved, 2 cached" in (again.folder / "run.log").read_text()
    assert len([p for p in tmp_path.iterdir() if not p.name.startswith(".")]) == 2


@pytest.mark.slow
def test_a_replaced_study_leaves_no_file_of_the_old_one(tmp_path):
    old = run_study(spec_for([f"results_dir={tmp_path}", "name=x", "load=carrier_launch"]))
    build_report(old.folder)
    before = {p.name for p in old.folder.iterdir()}
    assert {"loads.parquet", "load_timeseries.parquet", "timeseries.parquet", "figures",
            "tables", "report.md", "report.html"} <= before  # fmt: skip
    old_id = _run_id(old.folder / "summary.parquet")
    new = run_study(
        spec_for([f"results_dir={tmp_path}", "name=x", "sweep=speed", "sweep.v0_norm.num=8"])
    )
    assert new.folder == old.folder
    assert {p.name for p in new.folder.iterdir()} == {"summary.parquet", "config.yaml", "run.log"}
    assert _run_id(new.folder / "summary.parquet") != old_id
    assert "label: speed" in (new.folder / "config.yaml").read_text()


@pytest.mark.slow
def test_a_report_over_files_of_two_runs_fails(tmp_path):
    common = [f"results_dir={tmp_path}", "name=x", "runner.progress=false"]
    first = run_study(spec_for(common))  # the paper case, with series
    stale = (first.folder / "timeseries.parquet").read_bytes()
    run_study(spec_for([*common, "load=heavy_fast"]))  # replaces it, with series too
    (first.folder / "timeseries.parquet").write_bytes(stale)  # e.g. a copy from elsewhere
    with pytest.raises(MixedRunsError, match="timeseries.parquet is from another run"):
        build_report(first.folder)
    assert not (first.folder / "report.md").exists()
    proc = cli(common, module="pipeline.report")  # its command line (main(), in this process)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shipstudy: ") and "another run" in lines[0]


def _job(parent, name: str) -> None:
    """A job folder as a run leaves it, with its report."""
    folder = parent / name
    (folder / "figures").mkdir(parents=True)
    for f in ("summary.parquet", "config.yaml", "run.log", "report.md", "figures/fig08.png"):
        (folder / f).write_text("x")


def test_what_a_multirun_or_a_run_replaces_in_its_folder(tmp_path):
    """stale_outputs: the job folders a multirun did not write, the index of their reports,
    a single run's files of the same name; never a hidden folder or one shipstudy did not
    write; remove_outputs keeps a file a user put into a job folder."""
    from pipeline.housekeeping import remove_outputs, stale_outputs

    parent = tmp_path / "damping"
    for name in ("ship.b=80", "ship.b=106.7", "ship.b=130"):
        _job(parent, name)
    (parent / ".hidden").mkdir()
    (parent / ".hidden" / "summary.parquet").write_text("x")
    (parent / "notes").mkdir()  # a user's folder: no summary.parquet, no config.yaml
    for f in ("index.md", "index.html", "summary.parquet", "run.log"):
        (parent / f).write_text("x")
    multirun = {p.name for p in stale_outputs(parent, {"ship.b=80", "ship.b=130"})}
    assert multirun == {"ship.b=106.7", "index.md", "index.html", "summary.parquet", "run.log"}
    single = {p.name for p in stale_outputs(parent, None)}
    assert single == {"ship.b=80", "ship.b=106.7", "ship.b=130", "index.md", "index.html"}
    assert stale_outputs(tmp_path / "absent", None) == []
    (parent / "ship.b=80" / "mine.ipynb").write_text("{}")
    remove_outputs(parent / "ship.b=80")
    assert [p.name for p in (parent / "ship.b=80").iterdir()] == ["mine.ipynb"]
    remove_outputs(parent / "ship.b=130")
    assert not (parent / "ship.b=130").exists()


#: The README's multirun (``python -m pipeline.run -m name=damping ship.b=80,106.7,130
#: sweep=speed``), with a short sweep.
MULTIRUN = ["name=damping", "ship.b=80,106.7,130", "sweep=speed", "sweep.v0_norm.num=6",
            "runner.progress=false"]  # fmt: skip


@pytest.fixture(scope="module")
def readme_multirun(tmp_path_factory):
    """The README's multirun through the command line in a process of its own (the multirun's
    one; its later multiruns, and tests/test_docs.py's, run the command line's ``main()`` in
    process), and its report from the run's own overrides by the report's ``main()`` in this
    process (:func:`tests.pipeline.conftest.cli`: Hydra's multirun of the report, its index;
    the report's command line in a process: tests/pipeline/test_report.py): once, for the
    three tests below (the last works on a copy)."""
    results = tmp_path_factory.mktemp("multirun")
    run = run_cli(["-m", f"results_dir={results}", *MULTIRUN])
    assert run.returncode == 0, run.stderr
    rep = cli(["-m", f"results_dir={results}", *MULTIRUN], module="pipeline.report")
    assert rep.returncode == 0, rep.stderr
    return results


@pytest.mark.slow  # three Hydra jobs, then their reports
def test_a_multiruns_report_from_the_runs_own_overrides(readme_multirun):
    """One report per job and an index of them."""
    parent = readme_multirun / "damping"
    jobs = sorted(p for p in parent.iterdir() if p.is_dir())
    assert [j.name.split(",")[0] for j in jobs] == ["ship.b=106.7", "ship.b=130", "ship.b=80"]
    index = (parent / "index.md").read_text()
    for job in jobs:
        assert (job / "report.html").is_file() and (job / "figures").is_dir()
        assert f"({job.name}/report.html)" in index
        assert summary_digest(job / "summary.parquet") in index
        assert pd_b(job) in (80.0, 106.7, 130.0)  # one b per job
    assert (parent / "index.html").is_file()


@pytest.mark.slow
def test_multirun_jobs_read_as_one_table(readme_multirun):
    parent = readme_multirun / "damping"
    folders = sorted(p.name for p in parent.iterdir() if p.is_dir())
    assert len(folders) == 3 and all("ship.b=" in f for f in folders)
    table = ds.dataset(
        parent,
        format="parquet",
        exclude_invalid_files=True,
        ignore_prefixes=[".", "_", "timeseries", "figures", "tables", "index", "report"],
    ).to_table()
    assert sorted(table.column("b").unique().to_pylist()) == [80.0, 106.7, 130.0]
    assert table.num_rows == 3 * 12  # 6 speeds x 2 models per job
    assert not (readme_multirun / "outputs").exists()
    assert not (readme_multirun / "multirun").exists()


@pytest.mark.slow  # two more multiruns through the command line's main(), in process
def test_a_second_multirun_of_a_name_leaves_no_job_of_the_first(readme_multirun, tmp_path):
    """The README's multirun run twice with fewer values: the job the second did not write
    and the index of the first's reports are gone, and it says so; a multirun that stops on
    a bad job leaves the earlier jobs as they were; a single run of the name replaces them.
    (The multiruns by the command line's ``main()`` in this process,
    :func:`tests.pipeline.conftest.cli`: Hydra's launcher and its callback, the lines and exit
    codes; the fixture's multirun is the one in a process of its own.)"""
    shutil.copytree(readme_multirun, tmp_path, dirs_exist_ok=True)
    common = [*MULTIRUN[:1], *MULTIRUN[2:], f"results_dir={tmp_path}"]
    parent = tmp_path / "damping"
    old = sorted(p.name for p in parent.iterdir() if p.is_dir())
    assert len(old) == 3 and (parent / "index.html").is_file()
    second = cli(["-m", *common, "ship.b=80,130"])
    assert second.returncode == 0, second.stderr
    jobs = sorted(p.name for p in parent.iterdir())
    assert jobs == [n for n in old if "106.7" not in n], jobs  # no index, no third job
    gone = [n for n in old if "106.7" in n][0]
    assert f"this multirun did not write: {gone}, index.md, index.html" in second.stderr
    for job in jobs:
        assert pd_b(parent / job) in (80.0, 130.0)
    # a multirun stopped by an invalid job: the earlier jobs stay, nothing is removed
    bad = cli(["-m", *common, "ship.b=80", "load.m=10,-1"])
    assert bad.returncode == 2 and "load.m=-1" in bad.stderr
    assert "did not write" not in bad.stderr
    assert set(jobs) <= {p.name for p in parent.iterdir()}
    # a single run of the same name replaces the multirun's jobs
    # (in process: the command line's own path, pipeline.run.execute; the CLI's single runs
    # of a name are tested above)
    from pipeline.run import execute

    assert execute(spec_for(common)) == 0
    assert {p.name for p in parent.iterdir()} == {"summary.parquet", "config.yaml", "run.log"}


def pd_b(folder) -> float:
    """The one damping coefficient b of a job's summary."""
    (b,) = set(pq.read_table(folder / "summary.parquet", columns=["b"]).column("b").to_pylist())
    return b
