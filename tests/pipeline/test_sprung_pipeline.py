"""Sprung loads through the pipeline (issue #24): the gear and touch-down keys, their sweep
axes and per-load overrides, the loads table's and the load series' new columns with their
units, and bad values named by their key (exit 2, nothing written).

Oracle of the numbers: the production solver called directly on the same loads
(:func:`shipmodel.solve`, itself held to the sprung reference by
``tests/shipmodel/test_sprung_solver_against_reference.py``): the pipeline must carry its
results unchanged (a case's numbers do not depend on its batch), to rounding.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from numpy.testing import assert_allclose

from shipmodel import LoadCases, SolverSettings, paper_ship, solve
from tests.pipeline.conftest import cli, config_error, spec_for

SHIP = paper_ship()
SWEEP = ["sweep.touchdown.sink_rate=[0.0,3.3]", "sweep.gear.k=[1.0e4,2.0e4]"]


@pytest.mark.slow
def test_the_gear_and_touchdown_keys_reach_the_loads():
    """The load case's gear, a per-load override, and the sweep axes (innermost last)."""
    exp = spec_for(["load=carrier_landing", *SWEEP, "load.loads.0.gear.lift=0.25"]).experiments[0]
    assert exp.several and exp.n_cases == 4
    loads = [s[0] for s in exp.load_sets]
    assert [(ld.gear.k, ld.touchdown.sink_rate) for ld in loads] == [
        (1.0e4, 0.0), (1.0e4, 3.3), (2.0e4, 0.0), (2.0e4, 3.3)
    ]  # fmt: skip
    assert {(ld.gear.c, ld.gear.lift, ld.touchdown.t) for ld in loads} == {(360.0, 0.25, 0.0)}
    # a rigid load stays rigid: no gear unless its stiffness is set somewhere
    exp = spec_for(["load=carrier_launch"]).experiments[0]
    assert all(ld.gear is None and ld.touchdown is None for s in exp.load_sets for ld in s)


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["load.gear.lift=1.5"], "load.gear.lift"),
        (["load.gear.k=-1"], "load.gear.k"),
        (["load.gear.c=-5"], "load.gear.c"),
        (["load.gear.m_unsprung=20"], "load.gear.m_unsprung"),
        (["load.touchdown.t=-1"], "load.touchdown.t"),
        (["load.touchdown.sink_rate=-2"], "load.touchdown.sink_rate"),
        (["load.x0=30"], "load.x0"),
        (["load.model=force"], "load.gear"),
        (["sweep.gear.lift=[0.5,2.0]"], "sweep.gear.lift"),
        (["load.loads.0.gear.k=-3"], "load.loads.0.gear.k"),
        (["load.gear.k=null", "load.gear.c=10"], "load.gear.c"),
        (["solver.theta_term=true"], "solver.theta_term"),  # eq. (16)'s term: rigid loads only
        (["load=carrier_launch", "solver.theta_term=true", "load.loads.0.gear.k=2e4"],
         "solver.theta_term"),  # a gear on one entry of the loads list
        (["load=carrier_launch", "solver.theta_term=true", "sweep.touchdown.sink_rate=[0,1]"],
         "solver.theta_term"),  # a touch-down swept
    ],
)
def test_bad_sprung_values_name_their_key(overrides, key):
    line = config_error(["load=carrier_landing", *overrides])
    assert line is not None and line.startswith(key), line
    assert "\n" not in line


@pytest.mark.slow
def test_a_bad_gear_on_the_command_line_exits_2_and_writes_nothing(results):
    # the command line's main() in this process (tests.pipeline.conftest.cli; a bad value in a
    # process of its own: tests/pipeline/test_reliability.py)
    proc = cli(["load=carrier_landing", "load.gear.lift=1.5", f"results_dir={results}"])
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "load.gear.lift" in lines[0], proc.stderr
    assert not results.exists() or not any(results.rglob("*.parquet"))


@pytest.mark.slow
def test_a_landing_sweep_writes_the_solvers_sprung_results_with_units(results):
    # the command line's main() in this process (tests.pipeline.conftest.cli)
    proc = cli(["load=carrier_landing", *SWEEP, "name=landing", "solver.tau_num=21",
                    "timeseries=true", "runner.n_jobs=1", f"results_dir={results}"])  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    folder = results / "landing"
    loads = pd.read_parquet(folder / "loads.parquet")
    summary = pd.read_parquet(folder / "summary.parquet")
    assert len(loads) == 4 and loads["case_id"].is_unique and summary["case_id"].is_unique
    # the same loads, solved directly
    exp = spec_for(["load=carrier_landing", *SWEEP]).experiments[0]
    cases = [list(s) for s in exp.load_sets]
    ref = solve(LoadCases.from_cases(SHIP, cases), SolverSettings(), np.linspace(0, 2, 21))
    by_k = loads.set_index(["gear_k", "touchdown_sink_rate"]).sort_index()
    for i, (ld,) in enumerate(cases):
        row = by_k.loc[(ld.gear.k, ld.touchdown.sink_rate)]
        for k in ("gear_force_max", "t_gear_force_max", "compression_max", "bounces",
                  "airborne_time", "P_max_ratio"):  # fmt: skip
            assert_allclose(row[k], ref.load_metrics[k][i, 0], rtol=1e-12, err_msg=k)
    assert (loads["gear_c"] == 360.0).all() and (loads["gear_lift"] == 0.0).all()
    units = {f.name: f.metadata[b"unit"].decode() for f in pq.read_schema(folder / "loads.parquet")}
    assert units["gear_force_max"] == "lbf" and units["gear_k"] == "lbf/ft"
    assert units["gear_c"] == "lbf s/ft" and units["touchdown_sink_rate"] == "ft/s"
    assert units["compression_max"] == "ft" and units["airborne_time"] == "s"
    series = pd.read_parquet(folder / "load_timeseries.parquet")
    for k in ("w", "compression", "gear_force"):
        assert k in series and np.isfinite(series[k]).any(), k
    first = series[series["case_id"] == loads["case_id"].iloc[0]].sort_values("tau")
    on = first["on_deck"].to_numpy()
    # on the deck with a massless wheel, the wheel's contact force is the gear force
    assert_allclose(first["P"].to_numpy()[on], first["gear_force"].to_numpy()[on], rtol=1e-12)
