"""Panel meshes of hulls (``shipmodel.hydro.mesh``): hydrostatics and the checks of a user's mesh.

Oracles:

- a rectangular box's exact volume, centre of buoyancy and waterplane moments (the mesh
  integrator, ``polyhedron_hydrostatics``, is exact for flat faces: rounding only);
- the closed forms of the box barge (``L B T``, ``L B``, ``B L^3 / 12``) and of the Wigley hull
  (``4/9 L B T``, ``2/3 L B``, ``B L^3 / 30``), and the ``Hull``'s own integrals (Simpson's rule
  over its stations) for the Table 1 hull: the mesh of a hull built from its stations must
  match them within its resolution, the error falling as the square of the panel size;
- the topology of a closed, consistently oriented surface, for the faults of a user's mesh.

No panel-code solve here: these run without the optional extra.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from shipmodel.hydro import Hull, MeshHull, hull_mesh, polyhedron_hydrostatics
from shipmodel.parameters import ParameterError
from shipmodel.strip import strip_coefficients

RHO, G0 = 64.0 / 32.2, 32.2
WIGLEY = dict(L=19.2, B=1.92, T=1.2)
BOX = dict(L=19.2, B=2.592, T=0.6)


def box_mesh(
    L: float, B: float, T: float, n: int = 3, top: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """The five immersed faces of the box [0, L] x [-B/2, B/2] x [-T, 0], each cut into
    ``n x n`` quadrilaterals, normals out of the box; open at z = 0 (closed with ``top``)."""
    verts: list[np.ndarray] = []
    faces: list[np.ndarray] = []

    def face(origin, u, v):
        s = np.linspace(0.0, 1.0, n + 1)
        grid = origin + s[:, None, None] * u + s[None, :, None] * v
        idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1) + sum(len(p) for p in verts)
        verts.append(grid.reshape(-1, 3))
        q = np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], -1)
        faces.append(q.reshape(-1, 4))

    o = np.array
    face(o([0, -B / 2, -T]), o([0, B, 0]), o([L, 0, 0]))  # bottom, normal -z
    face(o([0, -B / 2, -T]), o([L, 0, 0]), o([0, 0, T]))  # starboard side, normal -y
    face(o([0, B / 2, -T]), o([0, 0, T]), o([L, 0, 0]))  # port side, normal +y
    face(o([0, -B / 2, -T]), o([0, 0, T]), o([0, B, 0]))  # stern, normal -x
    face(o([L, -B / 2, -T]), o([0, B, 0]), o([0, 0, T]))  # bow, normal +x
    if top:
        face(o([0, -B / 2, 0]), o([L, 0, 0]), o([0, B, 0]))  # top, normal +z
    v = np.concatenate(verts)
    _, first, inv = np.unique(np.round(v, 12), axis=0, return_index=True, return_inverse=True)
    return v[first], inv.ravel()[np.concatenate(faces)]


def test_the_integrals_of_a_flat_faced_box_are_exact():
    # Oracle: the box's volume L B T, centre (L/2, 0, -T/2), waterplane L B, first moment
    # L^2 B / 2, second moment L^3 B / 3 about x = 0. Exact for flat faces: rtol 1e-12
    # (rounding of sums over a few hundred triangles).
    L, B, T = 7.0, 2.0, 0.8
    v, f = box_mesh(L, B, T, n=4)
    hs = polyhedron_hydrostatics(v, f)
    assert_allclose(hs.volume, L * B * T, rtol=1e-12)
    assert_allclose(hs.centre, (L / 2, 0.0, -T / 2), rtol=1e-12, atol=1e-12)
    assert_allclose(hs.waterplane_area, L * B, rtol=1e-12)
    assert_allclose(hs.waterplane_x, L**2 * B / 2, rtol=1e-12)
    assert_allclose(hs.waterplane_xx, L**3 * B / 3, rtol=1e-12)
    assert_allclose(hs.vector_area, (0.0, 0.0, -L * B), atol=1e-12)
    assert_allclose(hs.wetted_area, L * B + 2 * (L + B) * T, rtol=1e-12)


def _errors(hull: Hull, panels: int, closed: dict[str, float]) -> dict[str, float]:
    """Relative errors of the full mesh's hydrostatics against ``closed``: volume, waterplane
    area, its first moment about G (relative to ``A_wp L``), its second moment about G, the
    centre of buoyancy from the stern (relative to ``L``) and above the keel."""
    v, f = hull_mesh(hull, panels=panels).full()
    hs = polyhedron_hydrostatics(v, f)
    got = {
        "volume": hs.volume,
        "waterplane": hs.waterplane_area,
        "moment": hs.waterplane_x,
        "inertia": hs.waterplane_xx,
        "lcb": hs.centre[0] + hull.lg,
        "kb": hs.centre[2] + float(np.max(hull.drafts)),
    }
    scale = {"moment": closed["waterplane"] * hull.L, "lcb": hull.L}
    return {k: abs(got[k] - want) / scale.get(k, abs(want)) for k, want in closed.items()}


def _closed(hull: Hull, volume: float, area: float, inertia: float) -> dict[str, float]:
    return {
        "volume": volume,
        "waterplane": area,
        "moment": (hull.lcf - hull.lg) * area,
        "inertia": inertia,
        "lcb": hull.lcb,
        "kb": hull.kb,
    }


@pytest.mark.parametrize("form", ["wigley", "box", "table1"])
def test_the_mesh_of_a_hull_has_its_hydrostatics_within_its_resolution(form):
    # Oracle: the closed forms of the Wigley hull and the box barge, and for the Table 1 hull
    # (no closed form) the Hull's own integrals over its 41 stations (C / (rho g0) of strip
    # theory for the waterplane's second moment about G); the centre of buoyancy's height
    # against the Hull's KB (its Lewis sections' centroids). A flat-panel mesh cuts the chords
    # of curved contours: its volume falls short by O(h^2), h the panel size. Bounds: the
    # errors measured at 600 panels rounded up (volume 1.5 %, waterplane 0.08 %, its second
    # moment 0.22 %, KB 1.0 %, LCB 5e-5 L); 4 times the panels (h halved) must cut each error
    # by at least 2.5 (second order gives 4; the rounding up of the panel counts per direction
    # costs some), down to a floor of 2e-4: the Table 1 hull's Simpson integrals over its
    # stations and the exact integrals of the monotone cubic between them that the mesh
    # follows differ by that much (measured: 8e-5 on its LCB).
    if form == "wigley":
        hull = Hull.wigley(WIGLEY["L"], WIGLEY["B"], WIGLEY["T"], rho_w=RHO, g0=G0)
        L, B, T = WIGLEY.values()
        closed = _closed(hull, 4 / 9 * L * B * T, 2 / 3 * L * B, B * L**3 / 30)
    elif form == "box":
        hull = Hull.box(BOX["L"], BOX["B"], BOX["T"], rho_w=RHO, g0=G0)
        L, B, T = BOX.values()
        closed = _closed(hull, L * B * T, L * B, B * L**3 / 12)
    else:
        hull = Hull.table1()
        inertia = strip_coefficients(hull, "inf").ship.C / (hull.rho_w * hull.g0)
        closed = _closed(hull, hull.volume, hull.waterplane_area, inertia)
    coarse = _errors(hull, 600, closed)
    fine = _errors(hull, 2400, closed)
    bounds = {"volume": 0.016, "waterplane": 1e-3, "moment": 2e-4, "inertia": 2.5e-3,
              "lcb": 1e-4, "kb": 0.011}  # fmt: skip
    for k, err in coarse.items():
        assert err <= bounds[k], (form, k, err)
        assert fine[k] <= max(err / 2.5, 2e-4), (form, k, err, fine[k])


def test_the_mesh_is_symmetric_closed_and_outward():
    # Oracle: a closed, outward surface's vector area is (0, 0, -A_wp) (the waterplane closes
    # it) and its half's mirror image is itself; exact to rounding.
    hull = Hull.table1(n=21)
    mesh = hull_mesh(hull, panels=300)
    assert mesh.symmetric and np.all(mesh.vertices[:, 1] >= 0.0)
    v, f = mesh.full()
    hs = polyhedron_hydrostatics(v, f)
    assert hs.volume > 0
    assert_allclose(hs.vector_area[:2], 0.0, atol=1e-12 * hs.wetted_area)
    assert_allclose(-hs.vector_area[2], hs.waterplane_area, rtol=1e-12)
    # the lid covers the waterplane inside the waterline, normals down
    lv, lf = mesh.lid_vertices, mesh.lid_faces
    t = lv[lf]
    lid_area = 0.5 * np.cross(t[:, 2] - t[:, 0], t[:, 3] - t[:, 1])
    assert np.all(lid_area[:, 2] < 0) and np.allclose(lv[:, 2], 0.0)
    assert_allclose(-2 * lid_area[:, 2].sum(), hs.waterplane_area, rtol=1e-12)
    # resolution: the panel count is met within the rounding up of the grid (plus caps)
    for n in (300, 1200):
        assert n <= hull_mesh(hull, panels=n).panels <= 1.25 * n


def _mesh_hull(v, f, **kw):
    return MeshHull(v, f, **{"L": 7.0, "Lg": 3.5, "k_yy": 1.75, "rho_w": RHO, "g0": G0, **kw})


def test_a_mesh_hull_has_the_box_hydrostatics_and_eq3_stiffness():
    # Oracle: the box's closed forms, c = rho g L B, g = 0 with G at midship,
    # C = rho g B L^3 / 12 (eq. 3's waterplane term); rtol 1e-12 (exact integrals).
    L, B, T = 7.0, 2.0, 0.8
    v, f = box_mesh(L, B, T, n=4)  # an even n: a row of vertices on y = 0
    mh = _mesh_hull(v, f)
    c, g, C = mh.stiffness()
    rg = RHO * G0
    assert_allclose((mh.volume, mh.lcb, mh.lcf, mh.kb), (L * B * T, L / 2, L / 2, T / 2),
                    rtol=1e-12)  # fmt: skip
    assert_allclose((c, C), (rg * L * B, rg * B * L**3 / 12), rtol=1e-12)
    assert abs(g) <= 1e-12 * c * L
    # G forward of midship puts the waterplane aft of G: g = G < 0 (eq. 22's signs)
    _, g_fwd, _ = _mesh_hull(v, f, Lg=4.0).stiffness()
    assert_allclose(g_fwd, rg * L * B * (L / 2 - 4.0), rtol=1e-12)
    # a symmetric half mesh gives the same; so do normals that all point in (turned out)
    half = v[:, 1] >= -1e-12
    keep = np.all(half[f], axis=1)
    used = np.unique(f[keep])
    remap = -np.ones(len(v), dtype=int)
    remap[used] = np.arange(len(used))
    hv = _mesh_hull(v[used], remap[f[keep]], symmetric=True)
    assert_allclose(hv.volume, L * B * T, rtol=1e-12)
    inward = _mesh_hull(v, f[:, ::-1])
    assert_allclose(inward.volume, L * B * T, rtol=1e-12)


@pytest.mark.parametrize(
    ("fault", "message"),
    [
        ("hole", "open: "),
        ("flipped", "inconsistent normals"),
        ("above", "not immersed"),
        ("submerged", "not floating"),
        ("dry", "not immersed"),
    ],
)
def test_a_bad_mesh_is_a_one_line_error_naming_the_mesh(fault, message):
    # Oracle: the fault made by hand; the message is one line under the key "mesh".
    v, f = box_mesh(7.0, 2.0, 0.8)
    if fault == "hole":
        f = f[1:]
    elif fault == "flipped":
        f = f.copy()
        f[5] = f[5, ::-1]
    elif fault == "above":
        v = v + np.array([0.0, 0.0, 0.3])
    elif fault == "dry":
        v = v + np.array([0.0, 0.0, 0.8])
    elif fault == "submerged":  # a closed box under water: no waterplane
        v, f = box_mesh(7.0, 2.0, 0.8, top=True)
        v = v - np.array([0.0, 0.0, 1.0])
    with pytest.raises(ParameterError) as err:
        _mesh_hull(v, f, name="hull.gdf")
    text = str(err.value)
    assert err.value.key == "mesh" and "hull.gdf" in text and message in text
    assert "\n" not in text

