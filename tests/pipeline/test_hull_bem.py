"""Ships whose hull is solved by the panel code (``ship.hull.method: bem``) through the pipeline.

Oracles: ``shipmodel.hydro`` called directly on the same hull and mesh (the pipeline adds no
arithmetic: the summary's coefficients are its coefficients, bit for bit); the store on disk
(a rerun with the panel code's solver made to fail must solve nothing); the command line's
contract for bad input (one line naming the key, exit 2, nothing written). Coarse meshes
(about 100 panels) keep each run to seconds; the README's ``make run`` example runs in the slow
test with a coarse mesh appended.
"""

from __future__ import annotations

import shlex
import shutil
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.bem_store import DiskStore
from pipeline.config import PROJECT_ROOT
from pipeline.report import build_report
from pipeline.run import run_study
from shipmodel.hydro import Hull, MemoryStore, coefficients, hull_mesh
from tests.pipeline.conftest import cli, config_error, spec_for

pytest.importorskip("capytaine", reason="the optional extra 'bem' (Capytaine) is not installed")

BEM = ["ship=table1_hull", "ship.hull.method=bem", "ship.hull.bem.panels=100"]
SMALL = ["sweep.v0_norm={start:0.2,stop:2.0,num:4}", "runner.progress=false"]


def write_gdf(path: Path, vertices: np.ndarray, faces: np.ndarray, isy: int = 1) -> Path:
    lines = ["shipstudy test mesh", "1.0 32.2", f"0 {isy}", str(len(faces))]
    for face in faces:
        lines += [" ".join(f"{c:.17g}" for c in vertices[i]) for i in face]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def solved_store(tmp_path_factory) -> Path:
    """Where the first test below keeps the panel code's solutions of the Table 1 hull at
    100 panels (``<results_dir>/.cache``): the README example's run reads them from a copy,
    as a user's second run would (the solves through the command line: ~7 CPU-s)."""
    return tmp_path_factory.mktemp("bem_results")


@pytest.mark.slow
def test_a_bem_run_carries_the_panel_codes_coefficients_and_a_rerun_solves_nothing(
    monkeypatch, solved_store
):
    store = DiskStore(solved_store / ".cache" / "bem")
    # one worker: here (the sweep below takes the workers' path)
    over = [f"results_dir={solved_store}", *BEM, *SMALL, "name=bem", "runner.n_jobs=1"]
    started = time.time() - 1.0  # the file system's stamps are coarser than time.time()
    spec = spec_for(over, store=store)
    res = run_study(spec)
    # the oracle: shipmodel.hydro on the same hull, its own store
    want = coefficients(Hull.table1(), "natural", method="bem", panels=100, store=MemoryStore())
    assert spec.ship == want.ship
    summary = res.summary
    assert (summary["hull_method"] == "bem").all() and (summary["hull_panels"] == want.panels).all()
    assert summary["a"].iloc[0] == want.ship.a
    assert summary["omega_pitch"].iloc[0] == want.omega_pitch
    freqs = pd.read_parquet(res.folder / "hull_frequencies.parquet")
    assert set(freqs["method"]) == {"strip", "bem"}
    bem = freqs[freqs["method"] == "bem"]
    assert np.isinf(bem["omega"].iloc[-1]) and bem["b"].iloc[-1] == 0.0
    assert len(bem) == 30 + 2 + 1  # the grid, the two frequencies used, inf
    coeffs = pd.read_parquet(res.folder / "hull_coefficients.parquet").set_index("method")
    assert coeffs.loc["bem", "A"] == want.ship.A and coeffs.loc["bem", "panels"] == want.panels
    assert coeffs.loc["strip", "c"] == coeffs.loc["bem", "c"]  # the waterplane's, both
    files = sorted(store.folder.glob("*.npz"))
    assert len(files) == 1 and files[0].stat().st_mtime >= started  # solved by this run

    # a rerun reads every frequency from the store: the solver must not be called
    def no_solve(*args, **kwargs):
        raise AssertionError("the panel code solved again")

    monkeypatch.setattr("shipmodel.hydro.bem._solve_chunk", no_solve)
    again = run_study(spec_for(over, store=store))
    pd.testing.assert_frame_equal(again.summary, summary)
    # the report: the four strip-vs-panel figures and the eq. (22) table's third column
    build_report(res.folder)
    for name in ("heave_inertia", "heave_damping", "pitch_inertia", "pitch_damping"):
        assert (res.folder / "figures" / f"hull_methods_{name}.png").stat().st_size > 10_000
    eq22 = pd.read_csv(res.folder / "tables" / "eq22_vs_strip.csv").set_index("coefficient")
    assert list(eq22.columns) == ["unit", "eq22", "strip", "ratio", "bem", "ratio_bem"]
    np.testing.assert_allclose(eq22.loc["A", "bem"], want.ship.A, rtol=1e-14)  # CSV text
    text = (res.folder / "report.md").read_text()
    assert "## Eq. (22) against strip theory and the panel code from Table 1's dimensions" in text


@pytest.mark.slow
def test_a_hull_sweep_solves_each_hull_once_in_workers_and_keeps_their_solutions(tmp_path):
    # Oracle: each hull alone through shipmodel.hydro (workers must change nothing), and the
    # store: one file per hull, written by the parent.
    store = DiskStore(tmp_path / ".cache" / "bem")
    beams = [2.4, 2.8]
    over = [f"results_dir={tmp_path}", *BEM, "ship.hull.bem.panels=60", "runner.n_jobs=2",
            "ship.hull.frequency=3.0", f"sweep.ship.hull.beam={beams}", *SMALL]  # fmt: skip
    spec = spec_for(over, store=store)
    ships = spec.experiments[0].ships
    assert [p.hull_config["beam"] for p in ships] == beams
    for p in ships:
        want = coefficients(p.hull, 3.0, method="bem", panels=60)
        assert p.ship == want.ship and not p.solutions
    # the study's own hull (here, its frequencies over the workers) and the sweep's two
    assert len(list(store.folder.glob("*.npz"))) == 3


def _bad_mesh(kind: str, folder: Path) -> Path:
    hull = Hull.table1(n=21)
    mesh = hull_mesh(hull, panels=100, lid=False)
    v = mesh.vertices + np.array([hull.lg, 0.0, 0.0])
    f = mesh.faces.copy()
    if kind == "open":
        f = np.delete(f, len(f) // 2, axis=0)
    elif kind == "flipped":
        f[len(f) // 2] = f[len(f) // 2][::-1]
    elif kind == "dry":  # the whole mesh above the waterplane
        v = v + np.array([0.0, 0.0, 2.0])
    return write_gdf(folder / f"{kind}.gdf", v, f)


MESH = ["ship=table1_hull", "ship.hull.method=bem", "ship.hull.form=mesh",
        *(f"ship.hull.{k}=null" for k in ("beam", "draft", "Cb", "Cwp", "LCB", "LCF", "n"))]


@pytest.mark.parametrize(
    ("kind", "says"),
    [
        ("open", "open: "),
        ("flipped", "inconsistent normals"),
        ("dry", "not immersed"),
        ("missing", "no such file"),
        ("garbage", "cannot read it as a mesh"),
    ],
)
def test_a_bad_mesh_file_is_one_line_naming_the_key(tmp_path, kind, says):
    # in-process, as the command line checks it (config_error); the command line itself below
    if kind in ("missing", "garbage"):
        path = tmp_path / "hull.gdf"
        if kind == "garbage":
            path.write_text("not a mesh\n1 2\n")
    else:
        path = _bad_mesh(kind, tmp_path)
    line = config_error([f"results_dir={tmp_path}", *MESH, f"ship.hull.mesh={path}", *SMALL])
    assert line is not None and "\n" not in line
    assert line.startswith(f"ship.hull.mesh='{path}'") and says in line, line


@pytest.mark.slow
def test_a_bad_mesh_on_the_command_line_exits_2_and_writes_nothing(tmp_path):
    """The command line's ``main()`` in this process (:func:`tests.pipeline.conftest.cli`; a
    bad value in a process of its own: tests/pipeline/test_reliability.py)."""
    path = _bad_mesh("open", tmp_path)
    results = tmp_path / "results"
    proc = cli([f"results_dir={results}", *MESH, f"ship.hull.mesh={path}", *SMALL])
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("shipstudy: invalid configuration: ")
    assert "ship.hull.mesh=" in lines[0] and "open: " in lines[0], lines[0]
    assert not results.exists()


@pytest.mark.slow
def test_a_mesh_file_gives_the_coefficients_of_its_mesh(tmp_path):
    # Oracle: shipmodel.hydro on the MeshHull the file holds (the reader's part is capytaine's).
    hull = Hull.table1(n=21)
    mesh = hull_mesh(hull, panels=100, lid=False)
    path = write_gdf(tmp_path / "t1.gdf", mesh.vertices + np.array([hull.lg, 0, 0]), mesh.faces)
    over = [f"results_dir={tmp_path}", "ship=table1_hull", "ship.hull.method=bem",
            "ship.hull.form=mesh", f"ship.hull.mesh={path}", "ship.hull.frequency=3.0",
            *(f"ship.hull.{k}=null" for k in ("beam", "draft", "Cb", "Cwp", "LCB", "LCF", "n")),
            *SMALL]  # fmt: skip
    spec = spec_for(over)
    p = spec.hull
    assert p.strip is None and p.hull.symmetric and p.hull.name == str(path)
    assert p.ship == coefficients(p.hull, 3.0, method="bem").ship
    np.testing.assert_allclose(p.ship.c, coefficients(hull, 3.0).ship.c, rtol=0.01)
    res = run_study(spec)
    s = res.summary
    assert (s["hull_form"] == "mesh").all() and (s["hull_n_stations"] == 0).all()
    assert s["hull_mesh"].iloc[0] == str(path)
    assert len(pd.read_parquet(res.folder / "hull_sections.parquet")) == 0
    assert set(pd.read_parquet(res.folder / "hull_frequencies.parquet")["method"]) == {"bem"}


@pytest.mark.parametrize(
    ("over", "key"),
    [
        (["ship.hull.method=panels"], "ship.hull.method"),
        (["ship.hull.bem.panels=3"], "ship.hull.bem.panels"),
        (["ship.hull.bem.panel_size=-1.0"], "ship.hull.bem.panel_size"),
        (["ship.hull.mesh=x.gdf"], "ship.hull.mesh"),
        (["ship.hull.method=strip", "ship.hull.form=mesh", "ship.hull.mesh=x.gdf"],
         "ship.hull.beam"),  # the parametric keys still set: the mesh form refuses them
    ],
)
@pytest.mark.slow
def test_bad_panel_code_keys_are_named(over, key, tmp_path):
    line = config_error([f"results_dir={tmp_path}", *BEM, *over, *SMALL])
    assert line is not None and "\n" not in line and key in line, line


@pytest.mark.slow
def test_a_mesh_hull_by_strip_theory_and_panels_of_a_mesh_are_refused(tmp_path):
    hull = Hull.table1(n=21)
    mesh = hull_mesh(hull, panels=100, lid=False)
    path = write_gdf(tmp_path / "t1.gdf", mesh.vertices + np.array([hull.lg, 0, 0]), mesh.faces)
    line = config_error([*MESH, f"ship.hull.mesh={path}", "ship.hull.method=strip", *SMALL])
    assert line.startswith("ship.hull.method='strip'") and "set ship.hull.method=bem" in line
    line = config_error([*MESH, f"ship.hull.mesh={path}", "ship.hull.bem.panels=500", *SMALL])
    assert line.startswith("ship.hull.bem.panels=500") and "mesh's own panels" in line


def _readme_bem_lines() -> list[str]:
    readme = (PROJECT_ROOT / "README.md").read_text()
    return [ln.strip() for ln in readme.splitlines()
            if ln.startswith("make run ARGS=") and "bem" in ln]  # fmt: skip


@pytest.mark.slow
def test_the_readme_panel_code_example_runs_as_written(tmp_path, solved_store):
    """The README's ``make run`` of the Table 1 hull by the panel code, its overrides as
    written (ARGS split as the recipe's shell splits them: shlex), with small grids and a
    coarse mesh appended, through the command line's own path in process
    (:func:`pipeline.run.execute`; ``make run`` and ``make report`` themselves: the strip-theory
    hull's README example, tests/pipeline/test_hull_config.py); the panel code's solutions of
    that hull and mesh in the results' store when the first test of this file has run (a copy
    of its store: the run reads them, as a second run does; the panel code's solves are that
    test's and the hull sweep's, in workers). Its report is built in process by the run test
    above (the panel code's figures and table)."""
    from pipeline.run import execute

    (line,) = _readme_bem_lines()
    assert line == "make run ARGS='ship=table1_hull ship.hull.method=bem study=paper'"
    make, target, args = shlex.split(line)
    assert (make, target) == ("make", "run") and args.startswith("ARGS=")
    if (solved_store / ".cache" / "bem").is_dir():  # the panel code's store only
        shutil.copytree(solved_store / ".cache" / "bem", tmp_path / ".cache" / "bem")
    over = [*shlex.split(args[5:]), f"results_dir={tmp_path}", "ship.hull.bem.panels=100",
            "study.experiments.speed_sweep.sweep.v0_norm.num=3",
            "study.experiments.mass_ratio_sweep.sweep.v0_norm.num=3",
            "study.experiments.speed_mass_ratio_map.sweep.v0_norm.num=2",
            "study.experiments.speed_mass_ratio_map.sweep.mass_ratio.num=2",
            "runner.progress=false"]  # fmt: skip
    spec = spec_for(over, store=DiskStore(tmp_path / ".cache" / "bem"))
    assert execute(spec) == 0
    summary = pd.read_parquet(spec.folder / "summary.parquet")
    assert (summary["hull_method"] == "bem").all() and (summary["hull_panels"] > 0).all()
    assert (summary["status"] == "ok").all()
    freqs = pd.read_parquet(spec.folder / "hull_frequencies.parquet")
    assert set(freqs["method"]) == {"strip", "bem"}
