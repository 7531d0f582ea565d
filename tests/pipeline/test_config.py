"""Every option of every config group composes and converts; names and keys are as documented;
the schema is closed, holds every default once and validates enumerations at composition;
studies reference load and sweep options; relative ``results_dir`` resolve as documented."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from hydra.errors import ConfigCompositionException

from pipeline import layout, schema
from pipeline.config import PROJECT_ROOT, ConfigError, load_study
from pipeline.expand import expand_cases
from shipmodel import SolverSettings, paper_ship, to_si
from tests.pipeline.conftest import CONF, compose_cfg, config_error, spec_for

GROUPS = {
    g: sorted(p.stem for p in (CONF / g).glob("*.yaml"))
    for g in ("ship", "load", "sweep", "study", "solver", "runner")
}


@pytest.mark.slow
@pytest.mark.parametrize(("group", "option"), [(g, o) for g, opts in GROUPS.items() for o in opts])
def test_every_option_composes_and_loads(group, option):
    overrides = [f"{group}={option}"]
    if group == "ship" and option.endswith("_si"):
        overrides.append("load=paper_case_si")
    if group == "load" and option.endswith("_si"):
        overrides.append("ship=bhattacharyya_9_1_si")
    if group == "sweep" and option.startswith("landing"):  # gear axes: a landing's load
        overrides.append("load=carrier_landing")
    spec = spec_for(overrides)
    assert spec.n_cases >= 1


@pytest.mark.slow
def test_defaults_are_the_paper_case():
    cfg = compose_cfg([])
    assert cfg.results_dir == "results" and cfg.mass_reference == "virtual"
    assert list(cfg.load.model) == ["mass", "force"]
    assert (cfg.load.m, cfg.load.x0, cfg.load.v0) == (10.0, 0.0, 20.0)
    spec = spec_for([])
    assert spec.name == "paper_case-single"
    assert spec.results_dir == PROJECT_ROOT / "results"
    assert spec.ship == paper_ship()
    assert spec.n_cases == 2 and spec.experiments[0].timeseries


def test_si_ship_is_the_us_ship_converted():
    spec = spec_for(["ship=bhattacharyya_9_1_si", "load=paper_case_si"])
    ref = to_si(paper_ship())
    for k in ("a", "b", "c", "d", "e", "g", "A", "B", "C", "D", "E", "G", "L", "Lg", "g0"):
        np.testing.assert_allclose(getattr(spec.ship, k), getattr(ref, k), rtol=1e-15)


@pytest.mark.slow
def test_paper_study_experiments():
    spec = spec_for(["study=paper"])
    assert spec.name == "paper"
    ex = {e.name: e for e in spec.experiments}
    assert set(ex) == {
        "time_histories",
        "speed_sweep",
        "mass_ratio_sweep",
        "contact_force_histories",
        "speed_mass_ratio_map",
    }
    assert ex["time_histories"].timeseries and ex["contact_force_histories"].timeseries
    v = ex["speed_sweep"].axes["v0_norm"]
    assert v.size >= 2000 and v[0] == 0.02 and v[-1] == 4.0
    assert list(ex["mass_ratio_sweep"].axes["mass_ratio"]) == [0.03, 0.06, 0.1]
    assert ex["speed_sweep"].n_cases == 2 * v.size


@pytest.mark.slow
def test_study_takes_ship_solver_runner_overrides():
    spec = spec_for(["study=paper", "ship.b=150", "solver.rtol=1.0e-9", "runner.n_jobs=1"])
    assert spec.ship.b == 150 and spec.solver.rtol == 1e-9 and spec.runner.n_jobs == 1


def test_sweep_range_and_list_axes():
    spec = spec_for(["sweep.v0={start:0.5,stop:60,num:2000}", "sweep.m=[4,10]"])
    (exp,) = spec.experiments
    assert exp.axes["v0"].size == 2000 and exp.axes["v0"][-1] == 60
    assert list(exp.axes["m"]) == [4.0, 10.0]
    assert exp.n_cases == 2 * 2 * 2000
    assert not exp.timeseries  # a sweep keeps no series unless asked


def test_name_derives_from_load_and_sweep():
    assert spec_for(["sweep=speed"]).name == "paper_case-speed"
    assert spec_for(["name=demo"]).name == "demo"


def test_max_cases_guard():
    with pytest.raises(ConfigError, match="runner.max_cases"):
        spec_for(["sweep.v0={start:1,stop:2,num:1000}", "runner.max_cases=100"])


# --- closed schema: a key the schema does not know fails, with or without `+` ---------------

EXP = "study.experiments.speed_sweep"
UNKNOWN_KEYS = [
    (["+sweep.vo=[1,2]"], "sweep.vo"),
    (["sweep.vo=[1,2]"], "sweep.vo"),
    (["+load.mass=10"], "load.mass"),
    (["load.mass=10"], "load.mass"),
    (["+solver.rtoll=1.0e-9"], "solver.rtoll"),
    (["+runner.n_job=4"], "runner.n_job"),
    (["+report.colour=red"], "report.colour"),
    (["+ship.q=1.0"], "ship.q"),
    (["+nmae=demo"], "nmae"),
    (["study=paper", f"+{EXP}.sweep.vo=3"], f"{EXP}.sweep.vo"),
    (["study=paper", f"{EXP}.sweep.vo=3"], f"{EXP}.sweep.vo"),
    (["study=paper", f"+{EXP}.load.mm=3"], f"{EXP}.load.mm"),
    (["study=paper", f"+{EXP}.timeserie=true"], f"{EXP}.timeserie"),
    (["study=paper", "+study.nmae=x"], "study.nmae"),
    (["load=carrier_launch", "+load.loads.0.mass=3"], "load.loads.0.mass"),
]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("overrides", "key"), UNKNOWN_KEYS, ids=[" ".join(o) for o, _ in UNKNOWN_KEYS]
)
def test_an_unknown_key_is_refused_with_or_without_plus(overrides, key):
    line = config_error(overrides)
    assert line is not None and "\n" not in line
    assert line.startswith(f"{key}=") and "not a key of the schema; expected one of" in line


def test_load_study_refuses_a_plus_key_of_the_compose_api():
    cfg = compose_cfg(["+sweep.vo=[1,2]"])  # Hydra adds it; the schema does not know it
    with pytest.raises(ConfigError, match=r"^sweep\.vo=\[1, 2\]: not a key of the schema"):
        load_study(cfg)


# --- composition errors in one line, naming the override -------------------------------------

INVALID = "Invalid value '{0}', expected one of [{1}]"
NOT_A = "Value '{0}' of type 'str' could not be converted to {1}"
COMPOSITION_ERRORS = [
    (["runner.backend=mpi"],
     "runner.backend=mpi: " + INVALID.format("mpi", "loky, threading, multiprocessing, dask")),
    (["mass_reference=hull"],
     "mass_reference=hull: " + INVALID.format("hull", "virtual, displacement")),
    (["report.peak_window=middle"],
     "report.peak_window=middle: " + INVALID.format("middle", "overall, contact")),
    (["ship.units=imperial"], "ship.units=imperial: " + INVALID.format("imperial", "US, SI")),
    (["load=carrier_launch", "load.loads.0.model=rocket"],
     "load.loads.0.model=rocket: " + INVALID.format("rocket", "mass, force")),
    (["load.m=heavy"], "load.m=heavy: " + NOT_A.format("heavy", "Float")),
    (["runner.n_jobs=two"], "runner.n_jobs=two: " + NOT_A.format("two", "Integer")),
    (["ship=titanic"],
     "ship=titanic: no such option of ship; expected one of "
     "bhattacharyya_9_1, bhattacharyya_9_1_si, box_barge, table1_hull, wigley"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("overrides", "line"), COMPOSITION_ERRORS, ids=[" ".join(o) for o, _ in COMPOSITION_ERRORS]
)
def test_composition_errors_are_one_line_naming_the_override(overrides, line):
    assert config_error(overrides) == line


@pytest.mark.slow
def test_enumerations_are_checked_at_composition():
    for bad in ("runner.backend=mpi", "mass_reference=hull", "report.peak_window=middle"):
        with pytest.raises(ConfigCompositionException):
            compose_cfg([bad])
    cfg = compose_cfg(["runner.backend=threading", "mass_reference=displacement"])
    assert cfg.runner.backend == schema.Backend.threading
    spec = load_study(cfg)
    assert spec.runner.backend == "threading" and spec.mass_reference == "displacement"
    assert "backend: threading" in spec.config_yaml  # the recorded config holds plain names


# --- one definition of each default ----------------------------------------------------------


def test_solver_defaults_are_those_of_the_solver():
    """The schema's solver defaults (the only ones the pipeline uses) are the physics core's."""
    core = SolverSettings()
    conf = schema.SolverConf()
    common = {f.name for f in dataclasses.fields(schema.SolverConf)} & {
        f.name for f in dataclasses.fields(SolverSettings)
    }
    assert common == {"rtol", "free_periods", "min_steps", "max_entries", "max_steps", "theta_term"}
    for name in common:
        assert getattr(conf, name) == getattr(core, name), name
    assert spec_for([]).solver == core


def test_the_yaml_options_do_not_repeat_the_schema_defaults():
    def keys(path: Path) -> dict:
        return yaml.safe_load(path.read_text()) or {}

    assert keys(CONF / "solver" / "default.yaml") == {}
    assert keys(CONF / "runner" / "local.yaml") == {}
    assert keys(CONF / "runner" / "dask.yaml") == {"backend": "dask"}
    top = set(keys(CONF / "config.yaml"))
    assert top == {"defaults", "hydra"}, top
    cfg = compose_cfg([])
    for field in dataclasses.fields(schema.RunnerConf):
        assert cfg.runner[field.name] == field.default, field.name


# --- studies reference load and sweep options --------------------------------------------------

PAPER_AS_TOP_LEVEL = {  # each experiment of study=paper, composed from the top-level groups
    "time_histories": ["load=paper_case", "sweep=none"],
    "speed_sweep": ["load=paper_case", "load.v0=null", "sweep=speed"],
    "mass_ratio_sweep": [
        "load=paper_case", "load.m=null", "load.v0=null", "sweep=speed_mass_ratio",
    ],
    "contact_force_histories": [
        "load=paper_case", "load.m=null", "load.model=mass", "sweep.mass_ratio=[0.03,0.06,0.1]",
    ],
}  # fmt: skip


@pytest.mark.slow
def test_the_paper_study_is_its_load_and_sweep_options():
    """Each experiment of the paper study expands to the same case ids as the top-level load
    and sweep options it references, composed on their own."""
    study = expand_cases(spec_for(["study=paper"])).cases
    for name, overrides in PAPER_AS_TOP_LEVEL.items():
        mine = study[study["experiment"] == name].drop(columns=["experiment", "timeseries"])
        alone = expand_cases(spec_for(overrides)).cases.drop(columns=["experiment", "timeseries"])
        pd.testing.assert_frame_equal(mine.reset_index(drop=True), alone.reset_index(drop=True))
    mine = study[study["experiment"].isin(list(PAPER_AS_TOP_LEVEL))]
    assert len(mine) == 2 + 2 * 2000 + 2 * 3 * 2000 + 3


def test_studies_reference_their_options_through_the_defaults_list():
    for study in ("paper", "carrier"):
        text = yaml.safe_load((CONF / "study" / f"{study}.yaml").read_text())
        refs = [d for d in text["defaults"] if isinstance(d, dict)]
        assert any(next(iter(d)).startswith("/sweep@") for d in refs), study
        assert all(next(iter(d)).split("@")[0] in ("/load", "/sweep") for d in refs), study


# --- results_dir ---------------------------------------------------------------------------------


@pytest.mark.slow
def test_relative_results_dir_resolves_against_the_checkout_or_the_current_folder(
    tmp_path, monkeypatch
):
    assert layout.is_checkout() and layout.base_dir() == PROJECT_ROOT  # this test runs in one
    assert spec_for(["results_dir=out"]).results_dir == PROJECT_ROOT / "out"
    assert spec_for([f"results_dir={tmp_path}"]).results_dir == tmp_path
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(layout, "PROJECT_ROOT", tmp_path / "site-packages")  # as installed
    assert not layout.is_checkout(layout.PROJECT_ROOT)
    monkeypatch.setattr(layout, "is_checkout", lambda root=None: False)
    assert layout.base_dir() == tmp_path
    assert spec_for(["results_dir=out"]).results_dir == tmp_path / "out"
    assert spec_for(["results_dir='~/x'"]).results_dir == Path("~/x").expanduser()
