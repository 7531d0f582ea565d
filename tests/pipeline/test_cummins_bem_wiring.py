"""How the Cummins models of hulls are made: by the panel code (``ship.hull.method=bem``,
``ship.radiation=cummins``), which frequencies it is asked for, where its solutions are kept,
and what a mesh too coarse for the model says; a hull sweep's models over the run's workers.

The panel code itself is replaced by strip theory at the frequencies it is asked for (a
stand-in with the same output; a real panel solve of 40 frequencies at a mesh fine enough
for the model takes minutes, and the panel code's own results are held to their oracles in
``tests/shipmodel/test_bem_*.py``). Oracles: the mesh's resolved frequency
(:meth:`shipmodel.hydro.PanelMesh.max_frequency`) and the ship's natural frequencies
computed here; the model fitted directly (:func:`shipmodel.radiation.radiation_model`) on the
stand-in's data at that grid.
"""

from __future__ import annotations

import math
import pickle
from dataclasses import replace

import numpy as np
import pytest

import pipeline.cummins
from pipeline.bem_store import DiskStore
from pipeline.cummins import radiation_for
from pipeline.errors import ConfigError
from pipeline.spec import ShipPoint
from shipmodel.hydro import Hull, hydrodynamics, panel_mesh
from shipmodel.model import natural_frequencies
from shipmodel.radiation import radiation_data, radiation_model
from shipmodel.strip import strip_coefficients
from tests.pipeline.conftest import config_error, spec_for

SMALL = ["sweep.v0_norm={start:0.2,stop:2.0,num:3}", "runner.progress=false"]


@pytest.fixture
def panel_calls(monkeypatch):
    """The panel code's calls (frequencies and options), answered by strip theory."""
    calls: list[tuple[np.ndarray, dict]] = []

    def stand_in(hull, omegas, method="strip", **options):
        if method == "bem":
            calls.append((np.asarray(omegas, float), options))
        return hydrodynamics(hull, omegas)

    monkeypatch.setattr(pipeline.cummins, "hydrodynamics", stand_in)
    return calls


def _point(panels: int) -> ShipPoint:
    """The Table 1 hull as a ship whose hull the panel code solves with ``panels`` panels
    (its coefficients here by strip theory: the radiation model does not use them)."""
    hull = Hull.table1()
    ship = strip_coefficients(hull).ship
    return ShipPoint(ship, hull=hull, hull_config={"method": "bem", "bem": {"panels": panels}})


@pytest.mark.slow
def test_the_panel_code_is_asked_only_for_frequencies_its_mesh_resolves(panel_calls, tmp_path):
    point, store = _point(2500), DiskStore(tmp_path / "bem")
    run = radiation_for(point, {}, store)
    assert run.source == "bem"
    ((omegas, options),) = panel_calls
    mesh = panel_mesh(point.hull, panels=2500)
    w_lo, w_hi = natural_frequencies(point.ship)
    finite = omegas[np.isfinite(omegas)]
    assert omegas.size == 41 and math.isinf(omegas[-1]) and finite.size == 40
    # the top is the mesh's limit (11.7 rad/s), below eight times the pitch frequency (35)
    assert mesh.max_frequency(point.hull.g0) < 8.0 * w_hi
    assert finite.max() == pytest.approx(mesh.max_frequency(point.hull.g0), rel=1e-12)
    assert finite.min() == pytest.approx(0.2 * w_lo, rel=1e-12)
    assert options["mesh"].digest() == mesh.digest()
    assert options["store"] is store  # the study's store: a rerun solves nothing again
    want = radiation_model(radiation_data(hydrodynamics(point.hull, omegas)))
    assert run.model.order == want.order
    np.testing.assert_array_equal(run.model.Ar, want.Ar)


@pytest.mark.slow
def test_a_mesh_too_coarse_for_the_model_names_the_panels_key(panel_calls):
    # 100 panels resolve up to 5.7 rad/s, where the damping is still 45 % of its peak
    with pytest.raises(ConfigError) as err:
        radiation_for(_point(100), {})
    line = str(err.value)
    assert line.startswith("ship.hull.bem.panels=100: "), line
    mesh = panel_mesh(Hull.table1(), panels=100)  # 120 panels: the mesh the line names
    assert f"mesh ({mesh.panels} panels)" in line
    assert "finer mesh" in line and "\n" not in line
    ((omegas, _),) = panel_calls
    hull = Hull.table1()
    assert np.max(omegas[np.isfinite(omegas)]) == pytest.approx(
        panel_mesh(hull, panels=100).max_frequency(hull.g0), rel=1e-12
    )


@pytest.mark.slow
def test_a_hull_sweeps_models_are_fitted_over_the_mapper_once_each(monkeypatch):
    """Each distinct hull's model once, all in one call of the mapper (the run's workers),
    equal to the model fitted here, serially, on the same hull; a hull whose fit fails names
    its key, as the serial path does."""
    monkeypatch.setattr(pipeline.cummins, "_MEMO", {})
    calls: list[int] = []

    def recording(fn, jobs):  # here, but every job and result as a worker would see it
        calls.append(sum(1 for job in jobs if isinstance(job[0], ShipPoint)))
        return pickle.loads(pickle.dumps(fn(pickle.loads(pickle.dumps(list(jobs))))))

    over = ["ship=table1_hull", "ship.radiation=cummins", "sweep.ship.hull.beam=[2.4,2.8]", *SMALL]
    spec = spec_for(over, mapper=recording)
    points = spec.experiments[0].ships
    assert [p.values["hull.beam"] for p in points] == [2.4, 2.8]
    assert calls[-1] == 2  # the two hulls' fits in one call, after the hulls' own
    assert points[0].radiation.id != points[1].radiation.id
    want = radiation_for(replace(points[1], radiation=None), {})
    assert points[1].radiation.id == want.id  # the digest of M_inf and the realisation
    np.testing.assert_array_equal(points[1].radiation.model.Ar, want.model.Ar)
    bad = config_error([*over, "ship.hydro.fit.max_order=2"])
    assert bad is not None and bad.startswith("ship.hydro.fit.max_order="), bad
