"""Each figure family drawn from a small synthetic study whose answer is known: the Parquet
files are written here from closed-form values (no solver), and every figure is checked for
ink (pixel variance) and for its data, read back from the figure's own arrays."""

from __future__ import annotations

import json

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pyarrow as pa  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402
import pytest  # noqa: E402
import yaml  # noqa: E402
from numpy.testing import assert_allclose  # noqa: E402

from pipeline.report.data import StudyData  # noqa: E402
from pipeline.report.figures import comparisons, paper, several  # noqa: E402

SHIP = dict(a=164.5, b=106.7, c=5000.0, d=1.0, e=2.0, g=3.0, A=4.0, B=5.0, C=48306.24, D=1.0,
            E=2.0, G=3.0, L=19.2, Lg=9.6, g0=32.174)  # fmt: skip
Z_ST, Z_QS, TH_QS = 0.01, 1.6, 1.1  # static heave [ft]; quasi-static envelopes [-]
# exact: the data below are written from these functions, and drawn values are compared to
# them at rtol 1e-12 (float64 round trip through Parquet and matplotlib is exact to ~1e-16)
RTOL = 1e-12


def z_contact(v, r, model):
    return 1.0 + 0.5 * np.exp(-((v - 0.5) ** 2) / 0.1) * (1 + r) * (1.0 if model == "mass" else 1.2)


def theta_contact(v, model):
    return 1.0 + 0.3 * np.sin(v) * (1.0 if model == "mass" else 1.1)


def p_min(v, r):
    return np.clip(1.0 - 4.0 * v * r, 0.0, None)


def _row(exp, model, r, v, **kw):
    sep = bool(p_min(v, r) == 0.0) if model == "mass" else False
    row = dict(
        case_id=f"{exp}-{model}-{r:.6g}-{v:.6g}", experiment=exp, model=model, m=r * SHIP["a"],
        mass_ratio=r, v0=v * np.sqrt(SHIP["L"] * SHIP["g0"]), v0_norm=v, x0=0.0, n_loads=1,
        acceleration=0.0, interval=np.nan, loads="", z_st=Z_ST, theta_st=1e-3, t1=1.0,
        z_max_norm=z_contact(v, r, model), z_max_norm_free=0.5,
        theta_absmax_norm=theta_contact(v, model), theta_absmax_norm_free=0.2,
        theta_max_norm=theta_contact(v, model), theta_min_norm=0.5,
        P_min_ratio=p_min(v, r) if model == "mass" else 1.0, P_max_ratio=1.0, separated=sep,
        tau_sep=0.5 if sep else np.nan, z_qs_max_norm=Z_QS, theta_qs_absmax_norm=TH_QS,
        status="ok", message="", **SHIP,
    )  # fmt: skip
    row.update(kw)
    return row


def _write(folder, name, df, config):
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = {b"shipstudy.config": yaml.safe_dump(config).encode(), b"shipstudy.units": b"US",
            b"shipstudy.run_id": b"synthetic"}  # fmt: skip
    pq.write_table(table.replace_schema_metadata(meta), folder / f"{name}.parquet")


TAU = np.linspace(0.0, 2.0, 41)
V = np.linspace(0.1, 2.0, 20)
HIST_SEP = 0.6  # the moving mass of "hist" loses contact here [t/t1]
CF = {0.03: np.nan, 0.06: np.nan, 0.1: 0.8}  # "cf": loss of contact per mass ratio


def _series(case_id, exp, model, r, tau_sep, scale):
    end = tau_sep if np.isfinite(tau_sep) else 1.0
    return pd.DataFrame(dict(
        case_id=case_id, experiment=exp, tau=TAU,
        phase=np.where(TAU <= end, "contact", "free"),
        z_norm=1.0 + scale * np.sin(np.pi * TAU), theta_norm=np.cos(np.pi * TAU) * scale,
        P_norm=r * (1.0 - 0.5 * TAU * scale), P_ratio=1.0 - 0.5 * TAU * scale,
    ))  # fmt: skip


@pytest.fixture(scope="module")
def paper_like(tmp_path_factory):
    """Experiments named unlike the paper's: histories of both models (the mass separates),
    one speed sweep, three mass ratios, a 12 x 15 grid, and contact histories at 3 ratios."""
    folder = tmp_path_factory.mktemp("synthetic_paper")
    rows, series = [], []
    for model, scale in (("mass", 1.0), ("force", 1.2)):
        sep = HIST_SEP if model == "mass" else np.nan
        row = _row("hist", model, 0.06, 0.5, separated=model == "mass", tau_sep=sep)
        rows.append(row)
        series.append(_series(row["case_id"], "hist", model, 0.06, sep, scale))
    for model in ("mass", "force"):
        rows += [_row("one", model, 0.06, v) for v in V]
        rows += [_row("three", model, r, v) for r in (0.03, 0.06, 0.1) for v in V]
    grid_r, grid_v = np.linspace(0.01, 0.12, 12), np.linspace(0.1, 3.0, 15)
    rows += [_row("grid", "mass", r, v) for r in grid_r for v in grid_v]
    for r, sep in CF.items():
        row = _row("cf", "mass", r, 0.5, separated=np.isfinite(sep), tau_sep=sep)
        rows.append(row)
        series.append(_series(row["case_id"], "cf", "mass", r, sep, 1.0 + r))
    _write(folder, "summary", pd.DataFrame(rows), {"study": {"name": "synthetic"}})
    _write(folder, "timeseries", pd.concat(series, ignore_index=True), {})
    return StudyData(folder), grid_r, grid_v


def _ink(fig) -> float:
    fig.canvas.draw()
    return float(np.asarray(fig.canvas.buffer_rgba())[..., :3].std() / 255)


def _vlines(ax) -> list[float]:
    """x of the vertical lines (axvline: two equal x in axes coordinates)."""
    out = []
    for line in ax.lines:
        x = np.asarray(line.get_xdata(), float)
        if x.size == 2 and x[0] == x[1] and line.get_ydata()[0] == 0 and line.get_ydata()[1] == 1:
            out.append(float(x[0]))
    return out


def _data_lines(ax):
    return [ln for ln in ax.lines if len(ln.get_xdata()) > 2]


@pytest.mark.slow
def test_the_paper_family_draws_the_known_data(paper_like):
    data, _, _ = paper_like
    fig, note = paper.fig05(data)
    assert note == "experiment hist" and _ink(fig) > 0.02
    ax = fig.axes[0]
    mass, force = _data_lines(ax)
    assert_allclose(mass.get_xydata(), np.c_[TAU, 1 + np.sin(np.pi * TAU)], rtol=RTOL)
    assert_allclose(force.get_xydata(), np.c_[TAU, 1 + 1.2 * np.sin(np.pi * TAU)], rtol=RTOL)
    assert sorted(_vlines(ax)) == [HIST_SEP, 1.0]  # loss of contact and the end of the deck
    labels = ax.get_legend_handles_labels()[1]
    assert any(f"loss of contact, moving mass, t/t1 = {HIST_SEP:.3g}" in t for t in labels)

    fig, _ = paper.fig07(data)  # contact phase only: the mass's curve ends at separation
    mass = _data_lines(fig.axes[0])[0]
    assert_allclose(mass.get_xdata(), TAU[TAU <= HIST_SEP], rtol=RTOL)
    assert HIST_SEP in _vlines(fig.axes[0])

    fig, note = paper.fig08(data)
    assert note == "experiment one" and _ink(fig) > 0.02
    for line, model in zip(_data_lines(fig.axes[0]), ("mass", "force"), strict=True):
        assert_allclose(line.get_xydata(), np.c_[V, z_contact(V, 0.06, model)], rtol=RTOL)

    fig, note = paper.fig09(data)
    assert note == "experiment three" and _ink(fig) > 0.02
    ax1, ax2 = fig.axes[:2]
    for i, r in enumerate((0.03, 0.06, 0.1)):
        assert_allclose(_data_lines(ax1)[i].get_xydata(), np.c_[V, z_contact(V, r, "mass")],
                        rtol=RTOL)  # fmt: skip
        assert_allclose(_data_lines(ax2)[i].get_ydata(), Z_ST * z_contact(V, r, "mass"),
                        rtol=RTOL)  # fmt: skip

    fig, note = paper.fig10(data)
    assert note == "experiment cf" and _ink(fig) > 0.02
    ax = fig.axes[0]
    for line, (r, sep) in zip(_data_lines(ax), CF.items(), strict=True):
        end = sep if np.isfinite(sep) else 1.0
        tau = TAU[TAU <= end]
        assert_allclose(line.get_xydata(), np.c_[tau, 1 - 0.5 * tau * (1 + r)], rtol=RTOL)
    assert sorted(_vlines(ax)) == [0.8, 1.0]


def test_the_comparisons_draw_the_known_data(paper_like):
    data, grid_r, grid_v = paper_like
    fig, note = comparisons.cmp_map(data)
    assert note == "experiment grid" and _ink(fig) > 0.02
    mesh = fig.axes[0].collections[0]
    want = z_contact(grid_v[None, :], grid_r[:, None], "mass")
    assert_allclose(np.asarray(mesh.get_array()).reshape(want.shape), want, rtol=RTOL)
    # the loss of contact of the grid (P_min = 0 where 4 v r >= 1) is drawn as a contour
    assert len(fig.axes[0].collections) >= 2

    fig, note = comparisons.cmp_amp(data)
    ax1, ax2 = fig.axes[:2]
    assert_allclose(_data_lines(ax1)[0].get_ydata(), z_contact(V, 0.06, "mass") / Z_QS,
                    rtol=RTOL)  # fmt: skip
    floors = [ln.get_ydata()[0] for ln in ax2.lines if len(ln.get_ydata()) == 2]
    assert any(abs(f - 1 / TH_QS) < 1e-12 for f in floors)  # the floor 1/envelope
    assert f"{1 / TH_QS:.3f}" in note and "initial value" in note

    fig, note = comparisons.cmp_ratio(data)
    assert note == "experiment three" and _ink(fig) > 0.02
    heave = _data_lines(fig.axes[0])[0]  # mass over force: 1/1.2 off the peak's Gaussian
    want = z_contact(V, 0.03, "mass") / z_contact(V, 0.03, "force")
    assert_allclose(heave.get_xydata(), np.c_[V, want], rtol=RTOL)

    fig, note = comparisons.cmp_pmin(data)
    assert note == "experiment three"
    assert_allclose(_data_lines(fig.axes[0])[2].get_ydata(), p_min(V, 0.1), rtol=RTOL)

    fig, _ = comparisons.cmp_pitch(data)
    assert_allclose(_data_lines(fig.axes[0])[1].get_ydata(), theta_contact(V, "force"),
                    rtol=RTOL)  # fmt: skip


M_SWEPT = np.array([2.0, 4.0, 6.0, 8.0])  # slug, each of 2 loads
A_SWEPT = np.array([5.0, 10.0, 15.0])
GAPS = np.array([0.5, 1.0, 1.5])


@pytest.fixture(scope="module")
def several_loads(tmp_path_factory):
    folder = tmp_path_factory.mktemp("synthetic_several")
    loads_json = json.dumps([{"model": "mass"}, {"model": "mass"}])
    rows, load_rows, lseries, series = [], [], [], []

    def add(exp, key, m_each, **kw):
        r = 2 * m_each / SHIP["a"]
        row = _row(
            exp,
            "mass",
            r,
            1.0,
            loads=loads_json,
            n_loads=2,
            m=2 * m_each,
            v0=np.nan,
            v0_norm=np.nan,
            x0=np.nan,
            case_id=f"{exp}-{key}",
            **kw,
        )
        row["z_max_norm"] = 1.0 + m_each / 10  # known peak against the swept mass
        rows.append(row)
        return row

    add("launch", "one", 10.0, separated=True, tau_sep=0.3)
    for k, (sep, tau_sep) in enumerate(((True, 0.3), (False, np.nan))):
        load_rows.append(dict(case_id="launch-one", experiment="launch", load=k, model="mass",
                              m=10.0, x0=2.0, v0=0.0, a=20.0, t_start=0.5, h=1.0, driven=True,
                              P_min_ratio=0.0 if sep else 0.9, P_max_ratio=1.1, separated=sep,
                              tau_sep=tau_sep, t_sep=tau_sep, t_leave=1.0, tau_leave=1.0,
                              departure="separated" if sep else "bow", status="ok"))  # fmt: skip
        lseries.append(pd.DataFrame(dict(case_id="launch-one", experiment="launch", load=k,
                                         tau=TAU, t=TAU, u=TAU, P=1.0, P_ratio=1.0 - TAU / 4,
                                         on_deck=TAU <= 1.0)))  # fmt: skip
    series.append(_series("launch-one", "launch", "mass", 0.1, 0.3, 1.0))
    for m in M_SWEPT:
        add("heavier", f"m{m}", m)
    for a in A_SWEPT:
        add("faster", f"a{a}", 10.0, acceleration=a)
    for gap in GAPS:
        add("gaps", f"i{gap}", 10.0, interval=gap)
    config = {"study": {"name": "synthetic", "experiments": {
        "heavier": {"sweep": {"m": {"start": 2.0, "stop": 8.0, "num": 4}}},
        "faster": {"sweep": {"a": [5.0, 10.0, 15.0]}},
        "gaps": {"sweep": {"interval": [0.5, 1.0, 1.5]}},
    }}}  # fmt: skip
    _write(folder, "summary", pd.DataFrame(rows), config)
    _write(folder, "timeseries", pd.concat(series, ignore_index=True), {})
    _write(folder, "loads", pd.DataFrame(load_rows), {})
    _write(folder, "load_timeseries", pd.concat(lseries, ignore_index=True), {})
    return StudyData(folder)


@pytest.mark.slow
def test_the_several_loads_family_draws_the_known_data(several_loads):
    data = several_loads
    assert len(data.summary) == 0 and len(data.several) == 1 + 4 + 3 + 3
    fig, note = several.ext_mass(data)
    assert note == "experiment heavier" and _ink(fig) > 0.02
    peak = _data_lines(fig.axes[0])[0]
    # in the sweep's own axis: m of each load in slug, not the total's m/M
    assert_allclose(peak.get_xydata(), np.c_[M_SWEPT, 1 + M_SWEPT / 10], rtol=RTOL)
    assert fig.axes[0].get_xlabel() == "m of each load [slug]"

    fig, note = several.ext_acceleration(data)
    assert note == "experiment faster"
    assert_allclose(fig.axes[0].lines[0].get_xdata(), A_SWEPT, rtol=RTOL)
    fig, note = several.ext_interval(data)
    assert note == "experiment gaps"
    assert_allclose(fig.axes[0].lines[0].get_xdata(), GAPS, rtol=RTOL)

    fig, note = several.ext_histories(data)
    assert note == "experiments launch" and _ink(fig) > 0.02
    heave, pitch, force = fig.axes[:3]
    assert_allclose(_data_lines(heave)[0].get_xydata(), np.c_[TAU, 1 + np.sin(np.pi * TAU)],
                    rtol=RTOL)  # fmt: skip
    on = TAU <= 1.0
    for k in (0, 1):
        assert_allclose(_data_lines(force)[k].get_xydata(), np.c_[TAU[on], 1 - TAU[on] / 4],
                        rtol=RTOL)  # fmt: skip
    for ax in (heave, pitch, force):  # load 0's loss of contact on every panel
        assert 0.3 in _vlines(ax) and 1.0 in _vlines(ax)


def test_the_history_names_t1_the_end_of_the_run_when_a_load_stays(several_loads):
    """t1 is the last departure, or the end of the run when a load stays on the deck (the
    README's arrested landing): the dotted line at t/t1 = 1 says which."""
    data = several_loads

    def labels(fig) -> set[str]:
        return {line.get_label() for line in fig.axes[0].lines}

    fig, _ = several.ext_histories(data)
    assert "t/t1 = 1 (last departure)" in labels(fig)
    saved = data.loads
    data.loads = saved.assign(
        departure=np.where(saved["load"] == 1, "stays", saved["departure"]), t_leave=np.nan
    )
    try:
        fig, _ = several.ext_histories(data)
        assert "t/t1 = 1 (end of the run: a load stays)" in labels(fig)
        assert "t/t1 = 1 (last departure)" not in labels(fig)
    finally:
        data.loads = saved


KS = np.array([1.0e4, 2.0e4, 4.0e4])  # gear stiffness [lbf/ft] of the synthetic landing map
VS = np.array([0.0, 1.0, 2.0, 3.0])  # sink rate [ft/s]


def load_factor(k, vs):  # the synthetic peak gear force over the weight, known
    return 1.0 + vs * np.sqrt(k / 1.0e4)


@pytest.fixture(scope="module")
def landings(tmp_path_factory):
    """A landing map (3 k x 4 sink rates, one geared load of 10 slug) and one landing with
    series beside the rigid load of the same landing (its twin)."""
    folder = tmp_path_factory.mktemp("synthetic_landing")
    w = 10.0 * SHIP["g0"]
    rows, load_rows, lseries, series = [], [], [], []
    rigid = dict(model="mass", m=10.0, x0=0.5, v0=25.0, a=-30.0, t_start=0.0, h=1.0,
                 driven=True, P_min_ratio=0.5, P_max_ratio=1.0, separated=False,
                 tau_sep=np.nan, t_sep=np.nan, t_leave=np.nan, tau_leave=np.nan,
                 departure="stays", status="ok")  # fmt: skip
    nan_gear = dict(gear_k=np.nan, gear_c=np.nan, gear_m_unsprung=np.nan, gear_lift=np.nan,
                    touchdown_t=np.nan, touchdown_sink_rate=np.nan, gear_force_max=np.nan,
                    t_gear_force_max=np.nan, compression_max=np.nan, bounces=np.nan,
                    airborne_time=np.nan)  # fmt: skip
    for k in KS:
        for vs in VS:
            cid = f"map-{k:g}-{vs:g}"
            rows.append(_row("map", "mass", 10.0 / SHIP["a"], 1.0, case_id=cid, n_loads=1,
                             loads=json.dumps([{"model": "mass"}]), m=10.0,
                             theta_absmax_norm=0.8 + 0.1 * vs,
                             theta_absmax_norm_free=0.0))  # fmt: skip
            load_rows.append(dict(rigid, case_id=cid, experiment="map", load=0, **dict(
                nan_gear, gear_k=k, gear_c=360.0, gear_m_unsprung=0.0, gear_lift=0.0,
                touchdown_t=0.0, touchdown_sink_rate=vs, gear_force_max=load_factor(k, vs) * w,
                t_gear_force_max=0.01, compression_max=0.01, bounces=float(vs > 2.5),
                airborne_time=0.0)))  # fmt: skip
    t = np.linspace(0.0, 5.0, 41)
    for cid, exp, geared in (("hist-sprung", "hist", True), ("hist-rigid", "rigid", False)):
        rows.append(_row(exp, "mass", 10.0 / SHIP["a"], 1.0, case_id=cid,
                         loads=json.dumps([{"model": "mass"}]), m=10.0))  # fmt: skip
        gear = dict(nan_gear, gear_k=2.0e4, gear_c=360.0, gear_m_unsprung=0.0, gear_lift=0.0,
                    touchdown_t=0.0, touchdown_sink_rate=3.3, gear_force_max=4 * w,
                    t_gear_force_max=0.01, compression_max=0.04, bounces=0.0,
                    airborne_time=0.0) if geared else nan_gear  # fmt: skip
        load_rows.append(dict(rigid, case_id=cid, experiment=exp, load=0, **gear))
        s = _series(cid, exp, "mass", 0.06, np.nan, 1.0 if geared else 0.5)
        s = s.iloc[: t.size].assign(t=t)
        series.append(s)
        force = w * (1 + np.exp(-t))
        lseries.append(pd.DataFrame(dict(case_id=cid, experiment=exp, load=0, tau=t / 5.0, t=t,
                                         u=t, P=force, P_ratio=1 + np.exp(-t), on_deck=True,
                                         w=t, compression=t,
                                         gear_force=force if geared else np.nan)))  # fmt: skip
    _write(folder, "summary", pd.DataFrame(rows), {"study": {"name": "synthetic"}})
    _write(folder, "timeseries", pd.concat(series, ignore_index=True), {})
    _write(folder, "loads", pd.DataFrame(load_rows), {})
    _write(folder, "load_timeseries", pd.concat(lseries, ignore_index=True), {})
    return StudyData(folder)


@pytest.mark.slow
def test_the_landing_family_draws_the_known_data(landings):
    from pipeline.report.figures import landing

    data = landings
    assert landing.FAMILY.applies(data)
    fig, note = landing.landing_map(data)
    assert note == "experiment map" and _ink(fig) > 0.02
    mesh = fig.axes[0].collections[0]
    want = load_factor(KS[:, None], VS[None, :])
    assert_allclose(np.asarray(mesh.get_array()).reshape(KS.size, VS.size), want, rtol=RTOL)
    pitch = np.asarray(fig.axes[1].collections[0].get_array()).reshape(KS.size, VS.size)
    assert_allclose(pitch, np.broadcast_to(0.8 + 0.1 * VS, pitch.shape), rtol=RTOL)

    fig, note = landing.landing_load_factor(data)
    assert note == "experiment map"
    lines = _data_lines(fig.axes[0])
    assert len(lines) == KS.size
    for k, line in zip(KS, lines, strict=True):
        assert_allclose(line.get_xydata(), np.c_[VS, load_factor(k, VS)], rtol=RTOL)
    assert_allclose(_data_lines(fig.axes[2])[0].get_ydata(), (VS > 2.5).astype(float))

    fig, note = landing.landing_histories(data)
    assert note == "case hist-sprung, rigid case hist-rigid" and _ink(fig) > 0.02
    t = np.linspace(0.0, 5.0, 41)
    gear = _data_lines(fig.axes[0])[0]
    assert_allclose(gear.get_xydata(), np.c_[t, 1 + np.exp(-t)], rtol=RTOL)
    labels = [ln.get_label() for ln in fig.axes[1].lines]
    assert "rigid mass" in labels and any(lab.startswith("sprung") for lab in labels)
