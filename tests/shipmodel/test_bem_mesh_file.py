"""A user's mesh file gives the coefficients of the same hull built from its stations.

Oracle: the panel code on the mesh built from the hull's stations (``hull_mesh``). The test
writes that mesh to a GDF file (WAMIT's format, which capytaine reads: the port half with the
symmetry flag ``ISY = 1``, and the whole hull without it) in the file's own axes (origin at
midship, not at G), reads it back with ``capytaine.load_mesh`` and solves it as a
``MeshHull`` with the same ``L``, ``Lg``, ``k_yy`` and water. The panels are the same (17
significant digits in the file), so the added mass and damping agree to the solver's rounding
for the half (1e-9 of each coefficient's scale). The whole mesh is solved without the
symmetry: capytaine's plain and symmetric solves of the same panels differ a little (measured
on this coarse mesh of warped panels up to 1.2e-3 of ``sqrt(A33 A55)`` on the couplings,
6e-4 on ``A55``; 1.5e-5 on a hemisphere), bound 3e-3;
the hydrostatics come from the mesh (its volume, its waterplane) and agree with the hull's
integrals within the mesh's resolution (200 panels: volume 3.7 % low, bound 5 %; waterplane
integrals 1 %).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from shipmodel.hydro import Hull, MeshHull, coefficients, hull_mesh, hydrodynamics
from shipmodel.hydro.bem import mesh_hull

cpt = pytest.importorskip("capytaine", reason="the optional extra 'bem' (Capytaine) is missing")

OMEGAS = np.array([2.5, 4.0, np.inf])


def write_gdf(path: Path, vertices: np.ndarray, faces: np.ndarray, isy: int) -> None:
    lines = ["shipstudy test mesh", "1.0 32.2", f"0 {isy}", str(len(faces))]
    for face in faces:
        lines += [" ".join(f"{c:.17g}" for c in vertices[i]) for i in face]
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.slow
def test_a_gdf_file_of_the_mesh_gives_the_hulls_coefficients(tmp_path):
    hull = Hull.table1(n=21)
    mesh = hull_mesh(hull, panels=200, lid=False)
    offset = np.array([hull.lg - 0.5 * hull.L, 0.0, 0.0])  # the file's origin at midship
    params = dict(L=hull.L, Lg=hull.lg, k_yy=hull.k_yy, rho_w=hull.rho_w, g0=hull.g0)
    ref = hydrodynamics(hull, OMEGAS, method="bem", mesh=mesh)
    full_v, full_f = mesh.full()
    for name, (v, f, isy, tol) in {
        "half.gdf": (mesh.vertices, mesh.faces, 1, 1e-9),
        "whole.gdf": (full_v, full_f, 0, 3e-3),
    }.items():
        path = tmp_path / name
        write_gdf(path, v + offset, f, isy)
        mh = mesh_hull(cpt.load_mesh(path), name=name, **params)
        assert isinstance(mh, MeshHull) and mh.symmetric == (isy == 1)
        got = hydrodynamics(mh, OMEGAS, method="bem", lid=False)
        assert got.panels == ref.panels
        m_mesh, m_hull = mh.rho_w * mh.volume, hull.rho_w * hull.volume
        a33 = (got.a - m_mesh, ref.a - m_hull)
        a55 = (got.A - mh.k_yy**2 * m_mesh, ref.A - hull.k_yy**2 * m_hull)
        s_m = np.sqrt(a33[1] * a55[1])
        s_b = np.sqrt(ref.b[0] * ref.B[0])  # the damping's scale (0 at infinite frequency)
        pairs = {"A33": (*a33, a33[1]), "A55": (*a55, a55[1])}
        pairs.update({k: (getattr(got, k), getattr(ref, k), s_m) for k in "dD"})
        pairs.update({k: (getattr(got, k), getattr(ref, k), s_b) for k in "bBeE"})
        for k, (x, y, scale) in pairs.items():
            assert np.all(np.abs(x - y) <= tol * scale), (name, k, x, y)
        # hydrostatics from the mesh, within its resolution
        assert_allclose(mh.volume, hull.volume, rtol=0.05)
        assert_allclose(mh.lcb, hull.lcb, atol=1e-3 * hull.L)
        ship = coefficients(mh, 3.0, method="bem", lid=False).ship
        strip = coefficients(hull, 3.0).ship
        assert_allclose((ship.c, ship.C), (strip.c, strip.C), rtol=0.01)
        assert_allclose(ship.g, strip.g, atol=0.01 * strip.c * hull.L)
