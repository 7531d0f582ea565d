"""Every option of every config group composes and converts; names and keys are as documented."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.config import PROJECT_ROOT, ConfigError
from shipmodel import paper_ship, to_si
from tests.pipeline.conftest import CONF, compose_cfg, spec_for

GROUPS = {
    g: sorted(p.stem for p in (CONF / g).glob("*.yaml"))
    for g in ("ship", "load", "sweep", "study", "solver", "runner")
}


@pytest.mark.parametrize(("group", "option"), [(g, o) for g, opts in GROUPS.items() for o in opts])
def test_every_option_composes_and_loads(group, option):
    overrides = [f"{group}={option}"]
    if group == "ship" and option.endswith("_si"):
        overrides.append("load=paper_case_si")
    if group == "load" and option.endswith("_si"):
        overrides.append("ship=bhattacharyya_9_1_si")
    spec = spec_for(overrides)
    assert spec.n_cases >= 1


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
