"""Panel meshes of a hull for the panel code, and their exact hydrostatics (pure numpy).

Axes (capytaine's; docs/model.md, "The panel code"): ``x`` forward, ``y``
to port, ``z`` up, the waterplane at ``z = 0``; a mesh describes the **immersed** hull, its
panels' normals pointing out of the hull into the water.

- :func:`hull_mesh`: the mesh of a :class:`~shipmodel.hydro.strip.Hull` from its stations and
  sections: each section's contour (its Lewis form's mapped contour, an empty station a
  vertical line on the centreline) sampled at equal fractions of its girth, the points joined
  from station to station along the hull (interpolated between the stations by a monotone
  cubic, ``scipy.interpolate.PchipInterpolator``, so that the mesh may be finer or coarser than
  the stations), flat transom caps where an end station has a beam, and a lid on the waterplane
  (against irregular frequencies). Only the port half ``y >= 0`` is built; the mesh is
  symmetric about ``y = 0`` (the port-starboard symmetry, which the panel code uses).
- :class:`MeshHull`: a hull given by a user's mesh (from a file, read by the pipeline), with
  the parameters a mesh cannot give (``L``, ``Lg``, ``k_yy``, ``rho_w``, ``g0``), checked
  (closed below the waterplane, immersed, consistent normals), and its hydrostatics from the
  mesh: volume, centre of buoyancy and the waterplane's integrals.
- :func:`polyhedron_hydrostatics`: the exact integrals of a polyhedral mesh closed by the
  waterplane (the divergence theorem on its triangles): volume, centre of buoyancy, waterplane
  area and its first and second moments.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import PchipInterpolator

from ..parameters import ParameterError
from .strip import DEFAULT_WATER, CentreOfGravity, Hull, lewis_coefficients, lewis_scale

__all__ = [
    "DEFAULT_PANELS",
    "Hydrostatics",
    "MeshHull",
    "PanelMesh",
    "hull_mesh",
    "polyhedron_hydrostatics",
    "reversed_faces",
]

#: Default resolution of :func:`hull_mesh`: panels on the hull (both sides, without the lid).
#: Converged on the Table 1 and Wigley hulls: against meshes of three times as many panels the
#: heave and pitch added mass and damping agree within 2 % over ``w sqrt(L/g0)`` in [1, 6]
#: (``tests/shipmodel/test_bem_convergence.py`` says how; the README gives the figures).
DEFAULT_PANELS = 1600
#: Clustering of the panels around the girth towards the waterline: fractions of the girth
#: ``(1 - s) u + s sin(pi u / 2)`` for equally spaced ``u`` (0: equal panels).
_GIRTH_STRETCH = 0.5
#: Points per section contour from which the girth fractions are interpolated.
_CONTOUR_SAMPLES = 2001


# --------------------------------------------------------------------------------------------
# Hydrostatics of a polyhedral mesh
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Hydrostatics:
    """Integrals of an immersed mesh closed by the waterplane ``z = 0`` (exact for its flat
    triangles; a quadrilateral counts as two triangles).

    Attributes
    ----------
    volume : displaced volume [length^3]
    centre : centre of buoyancy ``(x, y, z)`` [length] (``z < 0``: below the waterplane)
    waterplane_area : ``int dA`` over the waterplane [length^2]
    waterplane_x : first moment ``int x dA`` [length^3]
    waterplane_xx : second moment ``int x^2 dA`` [length^4]
    wetted_area : area of the mesh [length^2]
    vector_area : ``sum of n dS`` over the mesh [length^2]: ``(0, 0, -waterplane_area)`` for a
        mesh closed by the waterplane (the waterplane closes it, ``n = +z``)
    """

    volume: float
    centre: tuple[float, float, float]
    waterplane_area: float
    waterplane_x: float
    waterplane_xx: float
    wetted_area: float
    vector_area: tuple[float, float, float]


def _triangles(vertices: NDArray[np.float64], faces: NDArray[np.int_]) -> NDArray[np.float64]:
    """The faces as triangles ``(n, 3, 3)``: a quadrilateral ``abcd`` as ``abc`` and ``acd``; a
    face that repeats its last vertex (``abcc``) is the triangle ``abc``."""
    f = np.asarray(faces, dtype=np.int64)
    first = f[:, [0, 1, 2]]
    quad = f[:, 3] != f[:, 2]
    second = f[quad][:, [0, 2, 3]]
    return vertices[np.concatenate([first, second])]


def polyhedron_hydrostatics(vertices: ArrayLike, faces: ArrayLike) -> Hydrostatics:
    """Volume, centre of buoyancy and waterplane integrals of an immersed mesh (exact).

    With the mesh ``H`` closed by the waterplane ``W`` (``z = 0``, normal ``+z``), the divergence
    theorem on each triangle ``(v0, v1, v2)`` (normal out of the hull) gives
    ``nabla = sum (1/6) v0 . (v1 x v2)`` (tetrahedra from the origin, which lies on ``W``, so
    ``W`` adds nothing), the centre of buoyancy ``sum (1/6) v0 . (v1 x v2) (v0 + v1 + v2) / 4``
    over ``nabla``, and, for ``f(x, y)``, ``int_W f dA = -sum int_t f n_z dS``: minus the integral
    of ``f`` over each triangle's signed projection on the waterplane, exact for ``f = 1, x,
    x^2`` (a triangle's moments in closed form).

    Parameters
    ----------
    vertices : ``(n, 3)`` coordinates [length], capytaine's axes (``z`` up, waterplane ``z = 0``)
    faces : ``(m, 4)`` vertex indices, counter-clockwise seen from the water; a triangle repeats
        its last vertex

    Returns
    -------
    Hydrostatics
    """
    v = np.asarray(vertices, dtype=float)
    t = _triangles(v, np.asarray(faces))
    v0, v1, v2 = t[:, 0], t[:, 1], t[:, 2]
    cross = 0.5 * np.cross(v1 - v0, v2 - v0)  # area vectors
    vol_t = np.einsum("ij,ij->i", v0, np.cross(v1, v2)) / 6.0
    volume = float(np.sum(vol_t))
    centre = np.sum(vol_t[:, None] * (v0 + v1 + v2) / 4.0, axis=0) / volume if volume else 0 * v0[0]
    # signed projected areas on the waterplane (n_z dS), and the moments over each projection
    az = cross[:, 2]
    x0, x1, x2 = v0[:, 0], v1[:, 0], v2[:, 0]
    wp = -float(np.sum(az))
    wp_x = -float(np.sum(az * (x0 + x1 + x2) / 3.0))
    wp_xx = -float(np.sum(az * (x0**2 + x1**2 + x2**2 + x0 * x1 + x0 * x2 + x1 * x2) / 6.0))
    s = np.sum(cross, axis=0)
    return Hydrostatics(
        volume=volume,
        centre=(float(centre[0]), float(centre[1]), float(centre[2])),
        waterplane_area=wp,
        waterplane_x=wp_x,
        waterplane_xx=wp_xx,
        wetted_area=float(np.sum(np.linalg.norm(cross, axis=1))),
        vector_area=(float(s[0]), float(s[1]), float(s[2])),
    )


def _vector_areas(vertices: NDArray[np.float64], faces: NDArray[np.int_]) -> NDArray[np.float64]:
    """Vector area of each face, ``(1/2) (v2 - v0) x (v3 - v1)`` (exact for any quadrilateral,
    planar or not, and for a triangle ``abcc``): its normal times its area."""
    t = vertices[faces]
    return 0.5 * np.cross(t[:, 2] - t[:, 0], t[:, 3] - t[:, 1])


def _mirror(vertices: NDArray[np.float64], faces: NDArray[np.int_]) -> tuple[NDArray, NDArray]:
    """A half mesh (``y >= 0``) and its mirror image about ``y = 0`` as one mesh (the mirror's
    faces reversed so that their normals still point into the water), vertices merged."""
    mv = vertices * np.array([1.0, -1.0, 1.0])
    mf = faces[:, ::-1] + len(vertices)
    return _clean(np.concatenate([vertices, mv]), np.concatenate([faces, mf]))


def _clean(
    vertices: NDArray[np.float64], faces: NDArray[np.int_], tol: float = 1e-9
) -> tuple[NDArray[np.float64], NDArray[np.int_]]:
    """Merge vertices closer than ``tol`` times the mesh's size, drop repeated vertices within a
    face (a quadrilateral with two equal corners becomes a triangle) and faces of fewer than
    three distinct vertices or of no area."""
    v = np.asarray(vertices, dtype=float)
    size = float(np.max(np.ptp(v, axis=0))) if len(v) else 1.0
    key = np.round(v / (tol * max(size, 1e-300))).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    new_v = v[first]
    f = inverse[np.asarray(faces, dtype=np.int64)]
    out = []
    for row in f:
        uniq = [int(row[0])]
        for k in row[1:]:
            if int(k) != uniq[-1]:
                uniq.append(int(k))
        if len(uniq) > 1 and uniq[-1] == uniq[0]:
            uniq.pop()
        if len(uniq) == 3:
            uniq.append(uniq[2])
        if len(set(uniq)) >= 3:
            out.append(uniq[:4])
    faces_out = np.asarray(out, dtype=np.int64).reshape(-1, 4)
    if len(faces_out):
        area = np.linalg.norm(_vector_areas(new_v, faces_out), axis=1)
        faces_out = faces_out[area > (tol * size) ** 2]
    used = np.unique(faces_out)
    remap = -np.ones(len(new_v), dtype=np.int64)
    remap[used] = np.arange(len(used))
    return new_v[used], remap[faces_out]


# --------------------------------------------------------------------------------------------
# The mesh the panel code solves
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PanelMesh:
    """A hull's mesh for the panel code, in capytaine's axes with the origin above G.

    Attributes
    ----------
    vertices, faces : the hull's panels (``faces``: ``(m, 4)`` vertex indices, a triangle
        repeating its last vertex), normals out of the hull; with ``symmetric`` only the half
        ``y >= 0``
    lid_vertices, lid_faces : the lid's panels on the waterplane (normals down, into the hull);
        empty without a lid
    symmetric : the mesh is the half ``y >= 0`` of a hull symmetric about ``y = 0``
    rotation_centre : the point pitch turns about, G: ``(0, 0, z_G)`` [length] (the origin is
        above G, ``x`` from G positive towards the bow)
    source : how the mesh was made (``"hull"``: from stations; ``"mesh"``: a user's mesh)
    """

    vertices: NDArray[np.float64]
    faces: NDArray[np.int_]
    lid_vertices: NDArray[np.float64]
    lid_faces: NDArray[np.int_]
    symmetric: bool
    rotation_centre: tuple[float, float, float]
    source: str = "hull"

    @property
    def panels(self) -> int:
        """Panels of the hull, both sides (without the lid)."""
        return len(self.faces) * (2 if self.symmetric else 1)

    @property
    def lid_panels(self) -> int:
        """Panels of the lid, both sides."""
        return len(self.lid_faces) * (2 if self.symmetric else 1)

    def full(self) -> tuple[NDArray[np.float64], NDArray[np.int_]]:
        """The whole hull's vertices and faces (the half and its mirror image when
        ``symmetric``)."""
        if not self.symmetric:
            return self.vertices, self.faces
        return _mirror(self.vertices, self.faces)

    def max_panel_radius(self) -> float:
        """Largest distance from a panel's vertex centre to its vertices [length], hull and lid
        (capytaine's panel radius)."""
        r = 0.0
        for v, f in ((self.vertices, self.faces), (self.lid_vertices, self.lid_faces)):
            if len(f):
                pts = v[f]
                c = pts.mean(axis=1, keepdims=True)
                r = max(r, float(np.max(np.linalg.norm(pts - c, axis=-1))))
        return r

    def max_frequency(self, g0: float) -> float:
        """Highest frequency the mesh resolves [rad/s]: the deep-water wavelength
        ``2 pi g0 / w^2`` at least 8 panel radii (capytaine's rule of thumb for its warning)."""
        return math.sqrt(2.0 * math.pi * g0 / (8.0 * self.max_panel_radius()))

    def digest(self) -> str:
        """Content hash of the mesh, the lid, the symmetry and the rotation centre: 32 hex
        digits (BLAKE2b)."""
        h = hashlib.blake2b(digest_size=16, person=b"shipstudy-mesh-1")
        for arr in (self.vertices, self.faces, self.lid_vertices, self.lid_faces):
            a = np.ascontiguousarray(arr)
            h.update(str((a.dtype.str, a.shape)).encode())
            h.update(a.tobytes())
        h.update(repr((bool(self.symmetric), tuple(map(float, self.rotation_centre)))).encode())
        return h.hexdigest()


def _contours(hull: Hull, n_girth: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Half-breadth ``y`` and depth ``z`` (positive down) of each station's contour at
    ``n_girth + 1`` equal fractions of its girth, keel (``y = 0``) to waterline: arrays
    ``(stations, n_girth + 1)``."""
    t = np.linspace(0.0, 0.5 * np.pi, _CONTOUR_SAMPLES)
    u = np.linspace(0.0, 1.0, n_girth + 1)
    frac = (1.0 - _GIRTH_STRETCH) * u + _GIRTH_STRETCH * np.sin(0.5 * np.pi * u)
    n = len(hull.x)
    Y = np.zeros((n, n_girth + 1))
    Z = np.zeros((n, n_girth + 1))
    full = hull.beams > 0
    a1 = np.zeros(n)
    a3 = np.zeros(n)
    a1[full], a3[full] = lewis_coefficients(hull.beams[full], hull.drafts[full], hull.sigmas[full])
    ms = np.where(full, lewis_scale(np.where(full, hull.beams, 1.0), a1, a3), 0.0)
    zeta = np.exp(1j * t)
    for i in range(n):
        if full[i]:
            w = ms[i] * (zeta - a1[i] / zeta + a3[i] / zeta**3)
            y, z = np.imag(w), np.real(w)
        else:  # an empty station: the vertical line of its draft on the centreline
            y, z = np.zeros_like(t), hull.drafts[i] * (1.0 - t / t[-1])
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(y), np.diff(z)))])
        Y[i] = np.interp(frac * arc[-1], arc, y)
        Z[i] = np.interp(frac * arc[-1], arc, z)
    Y[:, 0] = 0.0  # the keel on the centreline
    Z[:, -1] = 0.0  # the waterline on the waterplane
    return Y, Z


def _quads(n0: int, n1: int, offset: int = 0) -> NDArray[np.int_]:
    """Faces of a structured ``n0 x n1`` grid of vertices (row-major), ``(i, k)`` to
    ``(i+1, k+1)``."""
    idx = np.arange(n0 * n1).reshape(n0, n1) + offset
    return np.stack(
        [idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]], axis=-1
    ).reshape(-1, 4)


def _orient(vertices: NDArray, faces: NDArray, outward: NDArray) -> NDArray:
    """Reverse the faces whose normal points against ``outward`` (a direction per face)."""
    flip = np.einsum("ij,ij->i", _vector_areas(vertices, faces), outward) < 0
    out = faces.copy()
    out[flip] = reversed_faces(faces[flip])
    return out


def reversed_faces(faces: NDArray[np.int_]) -> NDArray[np.int_]:
    """The faces with their vertex order reversed (``abcd -> dcba``, ``abcc -> cbaa``)."""
    out = faces[:, ::-1].copy()
    tri = faces[:, 3] == faces[:, 2]
    out[tri] = faces[tri][:, [2, 1, 0, 0]]
    return out


def resolution(hull: Hull, panels: int | None = None, panel_size: float | None = None
               ) -> tuple[int, int, int, float]:  # fmt: skip
    """Panels along the hull, around each half girth and across each half of the lid, and the
    panel size ``h`` [length], from a panel count or a panel size (not both; neither:
    :data:`DEFAULT_PANELS`).

    With the hull's length ``Lh`` (first to last station) and largest half girth ``Gmax``:
    ``h = panel_size`` or ``sqrt(2 Lh Gmax / panels)``; ``n_x = ceil(Lh / h)``,
    ``n_girth = ceil(Gmax / h)``, ``n_lid = ceil(Bmax / (2 h))``, each at least 2.
    """
    if panels is not None and panel_size is not None:
        raise ParameterError("panel_size", panel_size, "give panels or panel_size, not both")
    y, z = _contours(hull, 64)
    girth = float(np.max(np.sum(np.hypot(np.diff(y, axis=1), np.diff(z, axis=1)), axis=1)))
    length = float(hull.stations[-1] - hull.stations[0])
    if panel_size is not None:
        if not (isinstance(panel_size, int | float) and math.isfinite(panel_size)
                and panel_size > 0):  # fmt: skip
            raise ParameterError("panel_size", panel_size, "must be a length > 0")
        h = float(panel_size)
    else:
        n = DEFAULT_PANELS if panels is None else panels
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 16 <= n <= 200_000:
            raise ParameterError("panels", n, "must be an integer in [16, 200000]")
        h = math.sqrt(2.0 * length * girth / float(n))
    n_x = max(2, math.ceil(length / h - 1e-9))
    n_g = max(2, math.ceil(girth / h - 1e-9))
    n_l = max(2, math.ceil(0.5 * float(np.max(hull.beams)) / h - 1e-9))
    if 2 * n_x * n_g > 400_000:
        raise ParameterError("panel_size", panel_size, f"gives {2 * n_x * n_g} panels (> 400000)")
    return n_x, n_g, n_l, h


def hull_mesh(
    hull: Hull,
    *,
    panels: int | None = None,
    panel_size: float | None = None,
    lid: bool = True,
) -> PanelMesh:
    """The mesh of a hull's immersed part from its stations and sections (port half).

    Each section's contour (the Lewis form's mapped contour
    ``y + i z = Ms (zeta - a1/zeta + a3/zeta^3)`` on ``zeta = e^{it}``, ``0 <= t <= pi/2``; an
    empty station: the vertical line of its draft on the centreline) is sampled at
    ``n_girth + 1`` equal fractions of its girth; the points of equal fraction are joined along
    the hull through ``n_x + 1`` equally spaced positions from the first to the last station,
    interpolated between the stations by a monotone cubic (PCHIP: no overshoot, so no negative
    breadth near the ends). An end station with a beam gets a flat transom cap; the lid covers
    the waterplane inside the waterline with ``n_lid`` panels across each half beam.

    Parameters
    ----------
    hull : the hull
    panels : approximate number of panels on the hull (both sides, without the lid);
        default :data:`DEFAULT_PANELS`
    panel_size : panel size [length] instead of a count
    lid : a lid on the waterplane (irregular-frequency removal; default on)

    Returns
    -------
    PanelMesh
        symmetric, with the origin above G (``x' = x - Lg``) and the rotation centre at G:
        ``z_G = KG - T`` when the hull gives ``KG`` (``T`` its deepest draft), else on the
        waterplane (``z_G = 0``).

    Raises
    ------
    ParameterError
        ``panels`` or ``panel_size`` out of range (or both given); an end section whose depth
        is not monotonic along its contour (its transom cap cannot be meshed).
    """
    n_x, n_g, n_l, _ = resolution(hull, panels, panel_size)
    Y, Z = _contours(hull, n_g)
    x = hull.stations
    xs = np.linspace(x[0], x[-1], n_x + 1)
    Yi = np.clip(PchipInterpolator(x, Y, axis=0)(xs), 0.0, None)
    Yi[Yi <= 1e-12 * float(np.max(hull.beams))] = 0.0
    Zi = PchipInterpolator(x, Z, axis=0)(xs)
    Yi[:, 0] = 0.0
    Zi[:, -1] = 0.0
    xp = xs - hull.lg
    X = np.broadcast_to(xp[:, None], Yi.shape)
    verts = [np.stack([X, Yi, -Zi], axis=-1).reshape(-1, 3)]
    faces = [_quads(n_x + 1, n_g + 1)]
    outward = [np.tile([0.0, 1.0, -1.0], (len(faces[0]), 1))]
    offset = len(verts[0])
    # transom caps where an end station has a beam: the ruled surface from the centreline
    # (depth falling linearly from the keel to the waterline) to the contour, point for point,
    # n_lid panels across
    for i, sign in ((0, -1.0), (n_x, 1.0)):
        if Yi[i, -1] <= 1e-9 * float(np.max(hull.beams)):
            continue
        frac = np.linspace(0.0, 1.0, n_l + 1)[None, :]
        zc = (Zi[i, 0] * np.linspace(1.0, 0.0, n_g + 1))[:, None]
        cy = Yi[i][:, None] * frac
        cz = -((1.0 - frac) * zc + frac * Zi[i][:, None])
        cx = np.full(cy.shape, xp[i])
        cv = np.stack([cx, cy, cz], axis=-1).reshape(-1, 3)
        f = _quads(n_g + 1, n_l + 1)
        ax = _vector_areas(cv, f)[:, 0]
        if np.any(ax > 1e-12 * np.max(np.abs(ax))) and np.any(ax < -1e-12 * np.max(np.abs(ax))):
            raise ParameterError(
                "sigma", float(hull.sigmas[0 if i == 0 else -1]),
                f"the end section at x={xs[i]:g} folds over itself: its transom cap cannot be "
                "meshed",
            )  # fmt: skip
        verts.append(cv)
        faces.append(f + offset)
        outward.append(np.tile([sign, 0.0, 0.0], (len(f), 1)))
        offset += len(cv)
    v = np.concatenate(verts)
    f = _orient(v, np.concatenate(faces), np.concatenate(outward))
    v, f = _clean(v, f)
    if lid:
        frac = np.linspace(0.0, 1.0, n_l + 1)
        ly = Yi[:, -1][:, None] * frac[None, :]
        lx = np.broadcast_to(xp[:, None], ly.shape)
        lv = np.stack([lx, ly, np.zeros_like(ly)], axis=-1).reshape(-1, 3)
        lf = _quads(n_x + 1, n_l + 1)
        lf = _orient(lv, lf, np.tile([0.0, 0.0, -1.0], (len(lf), 1)))
        lv, lf = _clean(lv, lf)
    else:
        lv, lf = np.zeros((0, 3)), np.zeros((0, 4), dtype=np.int64)
    z_g = 0.0 if hull.KG is None else float(hull.KG) - float(np.max(hull.drafts))
    return PanelMesh(v, f, lv, lf, symmetric=True, rotation_centre=(0.0, 0.0, z_g))


# --------------------------------------------------------------------------------------------
# A hull given by a user's mesh
# --------------------------------------------------------------------------------------------


def _edges(faces: NDArray[np.int_]) -> NDArray[np.int_]:
    """Directed edges ``(a, b)`` of every face, in its vertex order."""
    out = []
    for row in faces:
        n = 3 if row[3] == row[2] else 4
        for k in range(n):
            out.append((int(row[k]), int(row[(k + 1) % n])))
    return np.asarray(out, dtype=np.int64).reshape(-1, 2)


def check_closed(
    vertices: NDArray[np.float64], faces: NDArray[np.int_], *, what: str, tol: float
) -> None:
    """Raise a ParameterError (key ``mesh``) unless the mesh is a consistently oriented surface
    closed by the waterplane: every edge shared by two faces that run it in opposite
    directions, except edges on the waterplane ``z = 0``, which belong to one face."""
    e = _edges(faces)
    und = np.sort(e, axis=1)
    uniq, inv, count = np.unique(und, axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    over = np.flatnonzero(count > 2)
    if over.size:
        p = vertices[uniq[over[0]]].mean(axis=0)
        raise ParameterError(
            "mesh", what, f"an edge near ({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g}) is shared by "
            f"{int(count[over[0]])} panels (not a surface)",
        )  # fmt: skip
    _, dcount = np.unique(e, axis=0, return_counts=True)
    if np.any(dcount > 1):
        dup = np.unique(e, axis=0)[np.flatnonzero(dcount > 1)[0]]
        p = vertices[dup].mean(axis=0)
        raise ParameterError(
            "mesh", what, "inconsistent normals: two neighbouring panels near "
            f"({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g}) are oriented oppositely",
        )  # fmt: skip
    single = uniq[count == 1]
    if single.size:
        zs = vertices[single][:, :, 2]
        below = np.flatnonzero(np.any(zs < -tol, axis=1))
        if below.size:
            p = vertices[single[below[0]]].mean(axis=0)
            raise ParameterError(
                "mesh", what, f"open: {below.size} edges below the waterplane bound a single "
                f"panel, e.g. near ({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g}) (a hole, or panels "
                "that do not share their vertices)",
            )  # fmt: skip


@dataclass(frozen=True, eq=False)
class MeshHull(CentreOfGravity):
    """A hull given by a mesh of its immersed part (capytaine's axes: ``x`` forward, ``y`` to
    port, ``z`` up, the waterplane ``z = 0``; the stern at the mesh's smallest ``x``).

    Attributes
    ----------
    vertices : ``(n, 3)`` coordinates [length]
    faces : ``(m, 4)`` vertex indices (a triangle repeats its last vertex)
    L : hull length [length] (the load crosses ``0..L`` from the stern)
    Lg : G measured from the stern [length]; ``None``: above the mesh's centre of buoyancy
    k_yy : pitch radius of gyration about G [length]; ``None``: ``0.25 L``
    rho_w, g0 : water density [mass/length^3] and gravity [length/s^2]; ``None``: the unit
        system's (:data:`~shipmodel.hydro.strip.DEFAULT_WATER`)
    units : ``"US"`` or ``"SI"``
    KG : height of G above the keel [length] (optional, as for :class:`Hull`)
    symmetric : the mesh is the half ``y >= 0`` of a hull symmetric about ``y = 0``
    name : where the mesh came from (a file name), for messages
    form : ``"mesh"``

    The mesh is checked at construction: it must lie below the waterplane (within
    ``1e-6`` of the mesh's size), reach it, be closed by it (every edge below it shared by two
    panels, the half mesh of a symmetric hull also open on ``y = 0``) and be oriented
    consistently; a mesh whose normals all point into the hull is turned outward.

    Raises
    ------
    ParameterError
        key ``mesh`` (the mesh's faults, one line each) or the field's name.
    """

    vertices: NDArray[np.float64]
    faces: NDArray[np.int_]
    L: float
    Lg: float | None = None
    k_yy: float | None = None
    rho_w: float | None = None
    g0: float | None = None
    units: str = "US"
    KG: float | None = None
    symmetric: bool = False
    name: str = "mesh"
    form: str = "mesh"
    _stats: dict[str, Any] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.units not in DEFAULT_WATER:
            raise ParameterError("units", self.units, f"expected one of {list(DEFAULT_WATER)}")
        for key in ("L", "Lg", "k_yy", "rho_w", "g0", "KG"):
            value = getattr(self, key)
            if value is None and key != "L":
                continue
            if (isinstance(value, bool) or not isinstance(value, int | float)
                    or not math.isfinite(value)):  # fmt: skip
                raise ParameterError(key, value, "expected a finite number")
            set_(self, key, float(value))
        rho, g = DEFAULT_WATER[self.units]
        set_(self, "rho_w", rho if self.rho_w is None else self.rho_w)
        set_(self, "g0", g if self.g0 is None else self.g0)
        set_(self, "k_yy", 0.25 * self.L if self.k_yy is None else self.k_yy)
        for key in ("L", "rho_w", "g0", "k_yy"):
            if not getattr(self, key) > 0:
                raise ParameterError(key, getattr(self, key), "must be > 0")
        v = np.asarray(self.vertices, dtype=float)
        f = np.asarray(self.faces)
        if v.ndim != 2 or v.shape[1] != 3 or len(v) < 3 or not np.all(np.isfinite(v)):
            raise ParameterError("mesh", self.name, "expected finite (n, 3) vertex coordinates")
        if f.ndim != 2 or f.shape[1] not in (3, 4) or len(f) < 1:
            raise ParameterError("mesh", self.name, "expected (m, 3) or (m, 4) faces")
        if f.shape[1] == 3:
            f = np.concatenate([f, f[:, 2:3]], axis=1)
        if np.any(f < 0) or np.any(f >= len(v)):
            raise ParameterError("mesh", self.name, "faces refer to vertices that do not exist")
        size = float(np.max(np.ptp(v, axis=0)))
        tol = 1e-6 * size
        if float(np.min(v[:, 2])) > -tol:
            raise ParameterError(
                "mesh", self.name, "not immersed: nothing below the waterplane z = 0 (the axes "
                "are capytaine's: z up, the waterplane at z = 0)",
            )  # fmt: skip
        if float(np.max(v[:, 2])) > tol:
            raise ParameterError(
                "mesh", self.name, f"not immersed: it reaches z = {np.max(v[:, 2]):.6g} above "
                "the waterplane z = 0 (give the immersed part, or a mesh the reader clips)",
            )  # fmt: skip
        v[np.abs(v[:, 2]) <= tol, 2] = 0.0
        v, f = _clean(v, f)
        if self.symmetric:
            if np.any(v[:, 1] < -tol):
                raise ParameterError(
                    "mesh", self.name, "a symmetric half mesh must lie in y >= 0"
                )
            v[np.abs(v[:, 1]) <= tol, 1] = 0.0
            fv, ff = _mirror(v, f)
        else:
            fv, ff = v, f
        check_closed(fv, ff, what=self.name, tol=tol)
        hs = polyhedron_hydrostatics(fv, ff)
        if hs.volume < 0:  # consistently inward: turn every panel outward
            f = reversed_faces(f)
            fv, ff = _mirror(v, f) if self.symmetric else (v, f)
            hs = polyhedron_hydrostatics(fv, ff)
        if float(np.max(v[:, 2])) < -tol or not hs.waterplane_area > 1e-6 * size**2:
            raise ParameterError(
                "mesh", self.name, "not floating: it has no waterplane (it does not reach z = 0, "
                "or is closed above it)",
            )  # fmt: skip
        set_(self, "vertices", v)
        set_(self, "faces", f)
        x_stern = float(np.min(fv[:, 0]))
        self._stats.update(hydrostatics=hs, x_stern=x_stern)
        lcb = hs.centre[0] - x_stern
        if self.Lg is not None and not 0 < self.Lg < self.L:
            raise ParameterError("Lg", self.Lg, f"G must lie on the hull, 0 < Lg < L = {self.L}")
        if not 0 < lcb < self.L:
            raise ParameterError(
                "mesh", self.name, f"its centre of buoyancy {lcb:.6g} from its stern is not "
                f"within 0 < x < L = {self.L}",
            )  # fmt: skip
        if self.KG is not None and self.KG < 0:
            raise ParameterError("KG", self.KG, "G must be above the keel, KG >= 0")

    # -- hydrostatics (the same names as Hull's) ---------------------------------------------

    @property
    def hydrostatics(self) -> Hydrostatics:
        """The mesh's hydrostatics in its own axes."""
        return self._stats["hydrostatics"]

    @property
    def x_stern(self) -> float:
        """The stern: the mesh's smallest ``x`` [length]."""
        return float(self._stats["x_stern"])

    @property
    def volume(self) -> float:
        """Displaced volume ``nabla`` [length^3]."""
        return self.hydrostatics.volume

    @property
    def displacement(self) -> float:
        """Displacement as a weight ``rho_w g0 nabla`` [force]."""
        return float(self.rho_w * self.g0 * self.volume)  # type: ignore[operator]

    @property
    def lcb(self) -> float:
        """Centre of buoyancy from the stern [length]."""
        return self.hydrostatics.centre[0] - self.x_stern

    @property
    def kb(self) -> float:
        """Centre of buoyancy above the keel (the mesh's lowest point) [length]."""
        v = self.vertices
        return self.hydrostatics.centre[2] - float(np.min(v[:, 2]))

    @property
    def draft(self) -> float:
        """Deepest draft [length]."""
        return -float(np.min(self.vertices[:, 2]))

    @property
    def waterplane_area(self) -> float:
        """Waterplane area [length^2]."""
        return self.hydrostatics.waterplane_area

    @property
    def lcf(self) -> float:
        """Centre of the waterplane from the stern [length]."""
        hs = self.hydrostatics
        return hs.waterplane_x / hs.waterplane_area - self.x_stern

    def stiffness(self) -> tuple[float, float, float]:
        """``c, g (= G), C`` of eq. (3) from the mesh's waterplane [force/length, force,
        force*length]: ``rho_w g0`` times ``int dA``, ``int x' dA``, ``int x'^2 dA`` with
        ``x' = x - x_G`` (and ``+ rho_w g0 nabla (KB - KG)`` in ``C`` when ``KG`` is given)."""
        hs = self.hydrostatics
        xg = self.x_stern + self.lg
        rg = float(self.rho_w * self.g0)  # type: ignore[operator]
        a0, a1, a2 = hs.waterplane_area, hs.waterplane_x, hs.waterplane_xx
        c = rg * a0
        g = rg * (a1 - xg * a0)
        C = rg * (a2 - 2.0 * xg * a1 + xg**2 * a0)
        if self.KG is not None:
            C += rg * self.volume * (self.kb - self.KG)
        return c, g, C

    def panel_mesh(self, *, lid: bool = True) -> PanelMesh:
        """The mesh in the panel code's frame (origin above G), with a lid when asked (built
        by the panel code, :func:`shipmodel.hydro.bem.panel_mesh`)."""
        xg = self.x_stern + self.lg
        v = self.vertices - np.array([xg, 0.0, 0.0])
        z_g = 0.0 if self.KG is None else float(self.KG) - self.draft
        empty = (np.zeros((0, 3)), np.zeros((0, 4), dtype=np.int64))
        return PanelMesh(v, self.faces, *empty, symmetric=self.symmetric,
                         rotation_centre=(0.0, 0.0, z_g), source="mesh")  # fmt: skip

