"""Sweeps over the ship (``sweep.ship.<key>``): the same cases as running each ship alone,
the ship axes outermost, unchanged case ids for an unswept ship, and bad ships named by their
sweep key."""

from __future__ import annotations

import hashlib

import numpy as np
import pandas as pd
import pytest

from pipeline.config import ConfigError
from pipeline.run import run_study
from shipmodel import paper_ship
from tests.pipeline.conftest import cli, config_error, spec_for

SPEEDS = ["sweep.v0_norm={start:0.1,stop:3.0,num:12}", "runner.n_jobs=1", "runner.cache=false"]
METRICS = ["z_st", "theta_st", "z_max_norm", "theta_absmax_norm", "P_min_ratio", "t_end"]


def _run(results, overrides):
    return run_study(spec_for([f"results_dir={results}", *SPEEDS, *overrides])).summary


@pytest.mark.slow
def test_a_ship_key_sweep_equals_the_ships_run_one_by_one(tmp_path):
    """Oracle: each ship as its own run (``ship.b=<value>``, no ship sweep)."""
    values = [80.0, 106.7, 130.0]
    swept = _run(tmp_path, ["name=swept", "sweep.ship.b=[80,106.7,130]"])
    assert len(swept) == 3 * 2 * 12
    # the ship axis is outermost: every b's block holds the whole load product
    assert list(swept["b"]) == [v for v in values for _ in range(24)]
    alone = pd.concat(
        [_run(tmp_path, [f"name=b{i}", f"ship.b={v}"]) for i, v in enumerate(values)],
        ignore_index=True,
    )
    pd.testing.assert_frame_equal(swept, alone, check_exact=True)


def test_two_ship_axes_and_a_load_axis_form_one_product(tmp_path):
    spec = spec_for(
        [
            f"results_dir={tmp_path}",
            "sweep.ship.b=[80,130]",
            "sweep.ship.C={start:40000,stop:60000,num:3}",
            "sweep.m=[5,10]",
        ]
    )
    (exp,) = spec.experiments
    assert exp.n_cases == 2 * 3 * 2 * 2  # b, C, model, m
    assert [p.values for p in exp.ships] == [
        {"b": b, "C": c} for b in (80.0, 130.0) for c in (40000.0, 50000.0, 60000.0)
    ]
    assert spec.ship == paper_ship()  # the study's own ship is unswept


def test_an_unswept_ship_keeps_todays_case_ids(tmp_path):
    """Oracle: the README's definition of case_id, computed here with hashlib directly."""
    summary = _run(tmp_path, ["name=ids"])
    ship = paper_ship()
    ship_values = [getattr(ship, k) for k in "a b c d e g A B C D E G L Lg g0".split()]
    for row in summary.itertuples():
        vec = [1.0 if row.model == "mass" else 2.0, *ship_values, row.m, row.x0, row.v0]
        data = np.asarray(vec, "<f8").tobytes()
        want = hashlib.blake2b(data, digest_size=8, person=b"shipstudy-case-v").hexdigest()
        assert row.case_id == want


def test_mass_reference_follows_each_ships_displacement(tmp_path):
    """m/M with M = displacement/g0 of the row's own ship."""
    summary = _run(
        tmp_path,
        ["name=disp", "mass_reference=displacement", "sweep.ship.displacement=[2000,3000]"],
    )
    np.testing.assert_allclose(
        summary["mass_ratio"], summary["m"] / (summary["displacement"] / summary["g0"]), rtol=1e-15
    )
    assert sorted(summary["displacement"].unique()) == [2000.0, 3000.0]


@pytest.mark.slow
def test_several_loads_with_a_ship_sweep_equal_one_by_one(tmp_path):
    over = ["load=carrier_launch", "runner.n_jobs=1", "runner.cache=false"]
    swept = run_study(
        spec_for([f"results_dir={tmp_path}", "name=s", "sweep.ship.B=[1500,2500]", *over])
    ).summary
    alone = pd.concat(
        [
            run_study(
                spec_for([f"results_dir={tmp_path}", f"name=s{v}", f"ship.B={v}", *over])
            ).summary
            for v in (1500, 2500)
        ],
        ignore_index=True,
    )
    pd.testing.assert_frame_equal(swept, alone, check_exact=True)


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["sweep.ship.a=[164.4,-1.0]"], "sweep.ship.a=-1.0"),
        (["sweep.ship.a=[0.05]"], "sweep.ship.a=0.05: gives ship.A"),  # a A - d D <= 0
        (["sweep.ship.L=[19.2,5.0]"], "sweep.ship.L=5.0"),  # Lg = 9.6 outside (0, L)
        (["sweep.ship.b=[]"], "sweep.ship.b=[]"),
        (["sweep.ship.b={start:1,stop:0,num:3}"], "sweep.ship.b="),
        (["sweep.ship.hull.beam=[2,3]"], "sweep.ship.hull.beam="),  # a coefficient ship
        (["sweep.ship.b={start:1,stop:2,num:600000}"], "runner.max_cases=1000000: "),
        (["study=paper", "study.experiments.speed_sweep.sweep.ship.Lg=[9.6,20.0]"], None),
    ],
)
@pytest.mark.slow
def test_bad_ship_sweeps_are_named_by_their_key(overrides, key):
    with pytest.raises(ConfigError) as info:
        spec_for(overrides)
    msg = str(info.value)
    assert "\n" not in msg
    if key is None:
        assert msg.startswith("study.experiments.speed_sweep.sweep.ship.Lg=20.0")
    else:
        assert msg.startswith(key), msg


def test_an_unknown_ship_sweep_key_fails_through_the_cli(tmp_path):
    # the command line's main() in this process (tests.pipeline.conftest.cli; a composition
    # error in a process of its own: tests/test_install.py's wheel)
    proc = cli([f"results_dir={tmp_path}", "sweep.ship.foo=[1,2]"])
    assert proc.returncode != 0 and "sweep.ship.foo" in proc.stderr
    assert not tmp_path.exists() or not any(tmp_path.iterdir())
    # a bad swept value: the command line's line, in process (the CLI prints it after
    # "shipstudy: invalid configuration: ", exit 2: tests/pipeline/test_reliability.py)
    assert config_error([f"results_dir={tmp_path}", "sweep.ship.a=[164.4,-1.0]"]) == (
        "sweep.ship.a=-1.0: the mass matrix must be positive definite (a > 0)"
    )


@pytest.fixture(scope="module")
def damping_sweep(tmp_path_factory):
    """The README's ``sweep.ship.b`` example on 12 speeds, run and reported once for the two
    report tests below."""
    from pipeline.report import build_report

    results = tmp_path_factory.mktemp("damping")
    res = run_study(
        spec_for([f"results_dir={results}", *SPEEDS, "name=damp", "sweep.ship.b=[80,106.7,130]"])
    )
    return res, build_report(res.folder)


@pytest.mark.slow
def test_the_report_draws_the_peaks_against_the_swept_key(damping_sweep):
    """Oracle: the peaks computed here from the summary with pandas (max over speeds of the
    larger of the contact and free maxima, per model and b)."""
    res, rep = damping_sweep
    assert rep.figures["ship_sweep_main"][0].stat().st_size > 10_000
    peaks = rep.tables["ship_sweep_main"].set_index(["model", "b"])
    s = res.summary
    want = np.fmax(s["z_max_norm"], s["z_max_norm_free"]).groupby([s["model"], s["b"]]).max()
    np.testing.assert_array_equal(peaks["z_peak"].sort_index(), want.sort_index())
    assert "## Ship sweeps: peaks against the swept key" in (res.folder / "report.md").read_text()
    md = (res.folder / "report.md").read_text()
    # the report's tables show every numeric column with its unit (README): b in lbf s/ft
    assert (
        "| model | b [lbf s/ft] | z_peak [-] | z_peak_dim [ft] | theta_peak [-] | "
        "P_min_ratio [-] | v0_norm_at_z_peak [-] |" in md
    )
    assert "Experiment main: per model and swept b" in md and "\nship_sweep_main\n" not in md


def test_the_ship_sweep_headers_carry_the_units_of_the_swept_key():
    import pandas as pd

    from pipeline.report.hull import ship_sweep_headers

    cols = ["model", "hull_beam", "hull_Cb", "C", "z_peak", "z_peak_dim"]
    df = pd.DataFrame(columns=cols)
    assert ship_sweep_headers(df, "SI") == (
        "model", "hull_beam [m]", "hull_Cb [-]", "C [N m/rad]", "z_peak [-]", "z_peak_dim [m]"
    )  # fmt: skip


@pytest.mark.slow
def test_a_ship_sweep_is_no_mass_ratio_sweep_in_the_report(tmp_path, damping_sweep):
    """Sweeping the heave inertia a changes m/M = m/a with the ship, not with the load: the
    report draws no Fig. 9 and no m/M map of it and tests no mass-ratio claim on it (they
    would compare ships); it pairs each ship's mass with its own force (the README's
    `sweep.ship.b` example: one m/M for every ship)."""
    from pipeline.report import build_report

    a = [150.0, 160.0, 170.0, 180.0, 190.0, 200.0, 210.0, 220.0, 230.0, 240.0]
    res = run_study(spec_for([f"results_dir={tmp_path}", *SPEEDS, "name=inertia",
                              f"sweep.ship.a={a}"]))  # fmt: skip
    assert res.summary["mass_ratio"].nunique() == len(a)  # m/M follows the ship
    rep = build_report(res.folder)
    for name in ("fig09_max_heave_mass_ratios", "cmp_max_heave_map"):
        assert name in rep.skipped and rep.skipped[name].endswith("on one ship"), name
    concl = rep.tables["conclusions"].set_index("conclusion")["verdict"]
    assert concl["A larger mass ratio gives a lower critical velocity"].startswith("n/a")
    # Fig. 8 draws the sweep of one ship: one line for the mass, one for the force
    from pipeline.report.data import StudyData
    from pipeline.report.figures.paper import single_ratio_sweeps

    groups, _ = single_ratio_sweeps(StudyData(res.folder))
    assert sorted(k["model"] for k, _ in groups) == ["force", "mass"]
    assert {k["a"] for k, _ in groups} == {a[0]}
    # b leaves m/M alone: the mass is paired with the force of its own ship, 12 speeds each
    res_b, rep_b = damping_sweep
    share = rep_b.tables["conclusions"].set_index("conclusion").loc[
        "Moving-force maxima exceed moving-mass maxima", "value"
    ]
    assert share.endswith("of 36 (speed, m/M) pairs of the two models"), share  # 3 x 12, not 9 x
    # the critical speeds name the ship of each row (three rows per model, told apart by b)
    crit = rep_b.tables["critical_speeds"]
    assert sorted(crit.loc[crit["model"] == "mass", "b"]) == [80.0, 106.7, 130.0]
    md = (res_b.folder / "report.md").read_text()
    assert "| x0 [ft] | b [lbf s/ft] | v_crit_norm [-] |" in md
    # one ship: no ship column (the report's table is analysis.critical_speeds of its data)
    from pipeline.analysis import critical_speeds

    plain = run_study(spec_for([f"results_dir={tmp_path}", *SPEEDS, "name=plain"]))
    assert "b" not in critical_speeds(StudyData(plain.folder).summary)
