"""The hull's heave and pitch hydrodynamics by a 3-D panel code (Capytaine, optional extra).

Capytaine (https://capytaine.org, the open-source linear potential-flow BEM solver, a rewrite
of Nemoh) solves the radiation problems of the hull's heave and pitch on deep water at zero
forward speed, with the free-surface Green function of Delhommeau's method. This module:

- builds the mesh (:func:`panel_mesh`: from a :class:`~shipmodel.hydro.strip.Hull`'s stations
  by :func:`~shipmodel.hydro.mesh.hull_mesh`, or a user's
  :class:`~shipmodel.hydro.mesh.MeshHull`), its port-starboard symmetry used (capytaine's
  ``ReflectionSymmetricMesh``: half the Green-function evaluations and two half-size linear
  systems), and a lid on the waterplane inside the waterline (capytaine's ``lid_mesh``: it
  removes the irregular frequencies of the boundary integral equation);
- solves each frequency's two radiation problems (the heave and the pitch about G), ``omega =
  inf`` directly (capytaine's infinite-frequency Green function), frequencies spread over
  ``n_jobs`` worker processes (joblib, loky, one thread each; results identical whatever
  ``n_jobs``);
- maps capytaine's axes and signs onto the paper's (docs/model.md, "The panel code").
  Capytaine: ``x`` forward, ``y`` to port, ``z`` up; heave positive up, pitch a rotation about
  ``+y`` (bow down). The paper: ``z`` down, ``theta`` stern-down (bow
  up). Both coordinates change sign, ``q_paper = S q_capytaine`` with ``S = -I``, and the
  matrices transform as ``S M S = M``: with the rotation centre at G,
  ``a = A33 + rho_w nabla``, ``b = B33``, ``A = A55 + k_yy^2 rho_w nabla``, ``B = B55``,
  ``d = -A35``, ``e = -B35``, ``D = -A53``, ``E = -B53`` (``Aij``: the force on dof ``i``
  from the motion of dof ``j``, capytaine's ``influenced_dof`` ``i`` and ``radiating_dof``
  ``j``; its time factor ``exp(-i w t)`` leaves added mass and damping as they are);
- keeps each hull's solutions in an injectable :class:`HydroStore` (the pipeline passes one on
  disk), keyed by a digest of the mesh, the water and the solver, one entry per frequency, so
  that a rerun, or a sweep that returns to a hull, solves nothing again.

The hydrostatic coefficients ``c, g, C`` do not need the panel code: a ``Hull``'s are its
waterplane integrals (as strip theory's), a ``MeshHull``'s its mesh's waterplane's.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import joblib
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..parameters import ParameterError
from .mesh import MeshHull, PanelMesh, hull_mesh, reversed_faces
from .results import HullCoefficients, HullHydrodynamics
from .strip import Hull

__all__ = [
    "BemUnavailable",
    "EXTRA",
    "HydroStore",
    "Mapper",
    "MemoryStore",
    "mesh_hull",
    "PanelCoefficients",
    "bem_hydrodynamics",
    "capytaine",
    "panel_mesh",
    "paper_signs",
    "radiation_matrices",
    "solve_frequencies",
]

#: The optional extra that installs the panel code.
EXTRA = "bem"
#: The degrees of freedom solved, in capytaine's names (heave, then pitch).
DOFS = ("Heave", "Pitch")


class BemUnavailable(ImportError):
    """The panel code (Capytaine) is not installed: the message names the extra."""


def capytaine() -> Any:
    """The ``capytaine`` module, or :class:`BemUnavailable` naming the extra to install."""
    try:
        return importlib.import_module("capytaine")
    except ImportError as err:
        raise BemUnavailable(
            f"the panel code needs the optional extra '{EXTRA}' (Capytaine): "
            f"pip install 'shipstudy[{EXTRA}]' ({err})"
        ) from None


class HydroStore(Protocol):
    """Where a hull's panel-code solutions are kept between calls (injectable: a dict in
    memory, files on disk). An entry maps array names to arrays; a missing key is ``None``."""

    def load(self, key: str) -> Mapping[str, NDArray[Any]] | None:
        """The entry saved under ``key``, or ``None``."""
        ...

    def save(self, key: str, arrays: Mapping[str, NDArray[Any]]) -> None:
        """Save (replace) the entry under ``key``."""
        ...


class MemoryStore:
    """A :class:`HydroStore` in memory (a dict), for one process."""

    def __init__(self) -> None:
        self.entries: dict[str, dict[str, NDArray[Any]]] = {}

    def load(self, key: str) -> Mapping[str, NDArray[Any]] | None:
        return self.entries.get(key)

    def save(self, key: str, arrays: Mapping[str, NDArray[Any]]) -> None:
        self.entries[key] = {k: np.array(v) for k, v in arrays.items()}


def panel_mesh(
    hull: Hull | MeshHull,
    *,
    panels: int | None = None,
    panel_size: float | None = None,
    lid: bool = True,
) -> PanelMesh:
    """The mesh the panel code solves for a hull: a ``Hull``'s from its stations
    (:func:`~shipmodel.hydro.mesh.hull_mesh`), a ``MeshHull``'s its own mesh with a lid
    generated inside its waterline (capytaine's ``generate_lid``, panels of the hull's mean
    size, on ``z = 0``).

    Raises
    ------
    ParameterError
        ``panels`` or ``panel_size`` given for a ``MeshHull`` (its mesh is its resolution), or
        out of range.
    BemUnavailable
        a ``MeshHull``'s lid needs capytaine.
    """
    if isinstance(hull, Hull):
        return hull_mesh(hull, panels=panels, panel_size=panel_size, lid=lid)
    if not isinstance(hull, MeshHull):
        raise ParameterError("hull", type(hull).__name__, "expected a Hull or a MeshHull")
    for key, value in (("panels", panels), ("panel_size", panel_size)):
        if value is not None:
            raise ParameterError(key, value, "a hull given by its mesh keeps the mesh's panels")
    base = hull.panel_mesh()
    if not lid:
        return base
    cpt = capytaine()
    mesh = cpt.Mesh(base.vertices, base.faces, auto_clean=False, auto_check=False)
    lid_mesh = mesh.generate_lid(z=0.0)
    lv = np.asarray(lid_mesh.vertices, dtype=float).reshape(-1, 3)
    lf = np.asarray(lid_mesh.faces, dtype=np.int64).reshape(-1, 4)
    return PanelMesh(base.vertices, base.faces, lv, lf, symmetric=base.symmetric,
                     rotation_centre=base.rotation_centre, source="mesh")  # fmt: skip


def mesh_hull(mesh: Any, *, name: str = "mesh", **params: Any) -> MeshHull:
    """A :class:`~shipmodel.hydro.mesh.MeshHull` from a capytaine mesh (what
    ``capytaine.load_mesh`` reads from a GDF, NEMOH, HAMS, STL or other file).

    The part above the waterplane is clipped off (capytaine's ``immersed_part``). A mesh
    symmetric about ``y = 0`` (``ReflectionSymmetricMesh``, plane ``xOz``: a GDF file's
    ``ISY = 1``) keeps its half and the symmetry (its half put on ``y >= 0``); any other
    symmetry is merged into the whole mesh.

    Parameters
    ----------
    mesh : a capytaine ``Mesh`` or ``ReflectionSymmetricMesh``
    name : the mesh's origin (a file name) for messages
    **params : :class:`~shipmodel.hydro.mesh.MeshHull`'s other fields (``L``, ``Lg``,
        ``k_yy``, ``rho_w``, ``g0``, ``units``, ``KG``)

    Raises
    ------
    ParameterError
        key ``mesh``: the mesh is not a valid hull (:class:`~shipmodel.hydro.mesh.MeshHull`).
    """
    cpt = capytaine()
    if not hasattr(mesh, "immersed_part"):
        raise ParameterError("mesh", name, f"not a mesh ({type(mesh).__name__})")
    symmetric = isinstance(mesh, cpt.ReflectionSymmetricMesh) and mesh.plane == "xOz"
    part = mesh.half if symmetric else mesh.merged()
    v = np.asarray(part.vertices, dtype=float).reshape(-1, 3)
    size = float(np.max(np.ptp(v, axis=0))) if len(v) else 0.0
    if len(v) and float(np.max(v[:, 2])) > 1e-6 * size and float(np.min(v[:, 2])) < 0:
        part = part.immersed_part()
        v = np.asarray(part.vertices, dtype=float).reshape(-1, 3)
    f = np.asarray(part.faces, dtype=np.int64).reshape(-1, 4) if part.nb_faces else np.zeros(
        (0, 4), dtype=np.int64
    )
    if symmetric and len(v) and float(np.max(v[:, 1])) <= 1e-6 * size:
        v = v * np.array([1.0, -1.0, 1.0])  # the half on y <= 0: its mirror image
        f = reversed_faces(f)
    return MeshHull(v, f, symmetric=symmetric, name=name, **params)


def _body(mesh: PanelMesh) -> Any:
    """The capytaine ``FloatingBody`` of a mesh, with heave and pitch about G."""
    cpt = capytaine()

    def build(v: NDArray[np.float64], f: NDArray[np.int_]) -> Any:
        m = cpt.Mesh(v, f, auto_clean=False, auto_check=False)
        return cpt.ReflectionSymmetricMesh(m, plane="xOz") if mesh.symmetric else m

    hull = build(mesh.vertices, mesh.faces)
    lid = build(mesh.lid_vertices, mesh.lid_faces) if len(mesh.lid_faces) else None
    dofs = cpt.rigid_body_dofs(only=DOFS, rotation_center=np.asarray(mesh.rotation_centre))
    return cpt.FloatingBody(mesh=hull, lid_mesh=lid, dofs=dofs, name="hull")


@contextlib.contextmanager
def _one_thread() -> Iterator[None]:
    """One BLAS/OpenMP thread in this process while solving (threadpoolctl, part of the
    extra), so that a solve in the parent gives the same bits as one in a worker."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - the extra installs it
        yield
        return
    with threadpool_limits(limits=1):
        yield


def _solve_chunk(
    mesh: PanelMesh, omegas: Sequence[float], rho: float, g0: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Added mass and damping matrices ``(k, 2, 2)`` (capytaine's signs, rows the influenced
    dof, columns the radiating one, heave then pitch) at each frequency of a chunk."""
    cpt = capytaine()
    body = _body(mesh)
    solver = cpt.BEMSolver()
    added = np.zeros((len(omegas), 2, 2))
    damping = np.zeros((len(omegas), 2, 2))
    with _one_thread():
        for n, w in enumerate(omegas):
            for j, dof in enumerate(DOFS):
                problem = cpt.RadiationProblem(body=body, omega=float(w), radiating_dof=dof,
                                               rho=rho, g=g0)  # fmt: skip
                res = solver.solve(problem, keep_details=False, _check_wavelength=False)
                for i, inf in enumerate(DOFS):
                    added[n, i, j] = res.added_mass[inf]
                    damping[n, i, j] = res.radiation_damping[inf]
    return added, damping


#: How frequencies may be spread over processes: ``mapper(fn, jobs) -> results`` (see
#: :func:`radiation_matrices`).
Mapper = Callable[[Callable[[list[Any]], list[Any]], Sequence[Any]], list[Any]]


def solve_frequencies(
    jobs: list[tuple[PanelMesh, float, float, float]],
) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Capytaine's ``(added, damping)`` ``(2, 2)`` matrices of each job ``(mesh, omega, rho,
    g0)``, in order (the jobs of one mesh solved in turn with one solver): what a
    :data:`Mapper` spreads over processes."""
    out: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
    start = 0
    while start < len(jobs):  # a run of jobs of one mesh and water: one body, one solver
        mesh, _, rho, g0 = jobs[start]
        key = (mesh.digest(), rho, g0)
        stop = start + 1
        while stop < len(jobs) and (jobs[stop][0] is mesh or (jobs[stop][0].digest(),
                                    jobs[stop][2], jobs[stop][3]) == key):  # fmt: skip
            stop += 1
        a, b = _solve_chunk(mesh, [job[1] for job in jobs[start:stop]], rho, g0)
        out.extend(zip(a, b, strict=True))
        start = stop
    return out


def _key(mesh: PanelMesh, rho: float, g0: float) -> str:
    """The store key of a mesh solved in water ``rho``, gravity ``g0``, by this capytaine."""
    cpt = capytaine()
    text = repr((mesh.digest(), float(rho), float(g0), str(cpt.__version__), "Delhommeau",
                 "indirect"))  # fmt: skip
    return hashlib.blake2b(text.encode(), digest_size=16, person=b"shipstudy-bem-1").hexdigest()


def radiation_matrices(
    mesh: PanelMesh,
    omegas: ArrayLike,
    *,
    rho: float,
    g0: float,
    n_jobs: int = 1,
    store: HydroStore | None = None,
    mapper: Mapper | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """Capytaine's added mass and damping matrices of the mesh's heave and pitch at each
    frequency, from the store where solved before, else solved (and saved).

    Parameters
    ----------
    mesh : the mesh (:func:`panel_mesh`)
    omegas : frequencies [rad/s], each > 0 (``inf`` allowed)
    rho : water density [mass/length^3]
    g0 : gravity [length/s^2]
    n_jobs : worker processes for the frequencies not in the store (1: in this process)
    store : where solutions are kept (``None``: none)
    mapper : how the frequencies not in the store are spread instead of ``n_jobs``:
        ``mapper(fn, jobs)`` returns ``fn``'s results for ``jobs`` in their order, ``fn``
        mapping a list of jobs to a list of results and callable on any partition of them in
        any process (:func:`solve_frequencies`; the pipeline passes its worker pool)

    Returns
    -------
    added, damping : ``(..., 2, 2)`` of the shape of ``omegas``: ``[[A33, A35], [A53, A55]]``
        [mass, mass*length, mass*length^2] and the same of ``B`` [per time], capytaine's signs
    solved : how many frequencies were solved (not in the store)
    """
    om = np.asarray(omegas, dtype=float)
    flat = om.ravel()
    if flat.size == 0:
        raise ParameterError("omega", [], "at least one frequency is needed")
    bad = flat[~(flat > 0)]
    if bad.size:
        raise ParameterError("omega", float(bad[0]), "the frequency must be > 0 (inf allowed)")
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int | np.integer) or n_jobs < 1:
        raise ParameterError("n_jobs", n_jobs, "must be an integer >= 1")
    key = _key(mesh, rho, g0)
    known: dict[float, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
    entry = store.load(key) if store is not None else None
    if entry is not None:
        for w, a, b in zip(entry["omega"], entry["added"], entry["damping"], strict=True):
            known[float(w)] = (np.asarray(a), np.asarray(b))
    todo = sorted({float(w) for w in flat} - set(known))
    if todo:
        if mapper is not None:
            jobs = [(mesh, w, rho, g0) for w in todo]
            pairs = mapper(solve_frequencies, jobs)
            a_new = np.stack([p[0] for p in pairs])
            b_new = np.stack([p[1] for p in pairs])
        else:
            workers = min(int(n_jobs), len(todo))
            if workers == 1:
                chunks = [_solve_chunk(mesh, todo, rho, g0)]
            else:
                parts = [todo[j::workers] for j in range(workers)]
                with joblib.parallel_config(backend="loky", inner_max_num_threads=1):
                    chunks = joblib.Parallel(n_jobs=workers)(
                        joblib.delayed(_solve_chunk)(mesh, p, rho, g0) for p in parts
                    )
                todo = [w for p in parts for w in p]
            a_new = np.concatenate([c[0] for c in chunks])
            b_new = np.concatenate([c[1] for c in chunks])
        for w, a, b in zip(todo, a_new, b_new, strict=True):
            known[w] = (a, b)
        if store is not None:
            ws = sorted(known)
            store.save(key, {
                "omega": np.asarray(ws, dtype=float),
                "added": np.stack([known[w][0] for w in ws]),
                "damping": np.stack([known[w][1] for w in ws]),
            })  # fmt: skip
    added = np.stack([known[float(w)][0] for w in flat]).reshape(om.shape + (2, 2))
    damping = np.stack([known[float(w)][1] for w in flat]).reshape(om.shape + (2, 2))
    return added, damping, len(todo)


def bem_hydrodynamics(
    hull: Hull | MeshHull,
    omegas: ArrayLike,
    *,
    panels: int | None = None,
    panel_size: float | None = None,
    lid: bool = True,
    n_jobs: int = 1,
    store: HydroStore | None = None,
    mesh: PanelMesh | None = None,
    mapper: Mapper | None = None,
) -> HullHydrodynamics:
    """The hull's ``a, b, d, e, A, B, D, E`` at each frequency by the panel code.

    ``a = A33 + rho_w nabla``, ``b = B33``, ``d = -A35``, ``e = -B35``,
    ``A = A55 + k_yy^2 rho_w nabla``, ``B = B55``, ``D = -A53``, ``E = -B53`` with capytaine's
    coefficients about G (module docstring: the sign mapping); ``nabla`` is the hull's volume
    (a ``Hull``'s own integral, as strip theory's, or a ``MeshHull``'s mesh volume).

    Parameters
    ----------
    hull : the hull
    omegas : frequencies [rad/s], each > 0 (``np.inf``: the infinite-frequency limit, solved
        directly; its damping is 0)
    panels, panel_size, lid : the mesh of a ``Hull`` (:func:`~shipmodel.hydro.mesh.hull_mesh`)
    n_jobs : worker processes for the frequencies (joblib, loky)
    store : where solutions are kept between calls (:class:`HydroStore`)
    mesh : a mesh already built by :func:`panel_mesh` (its options then are not used)
    mapper : spreads the frequencies instead of ``n_jobs`` (:func:`radiation_matrices`)

    Returns
    -------
    HullHydrodynamics
        arrays of the shape of ``omegas``, ``method="bem"``, the mesh's panel counts.
    """
    pm = mesh if mesh is not None else panel_mesh(hull, panels=panels, panel_size=panel_size,
                                                  lid=lid)  # fmt: skip
    om = np.asarray(omegas, dtype=float)
    added, damping, _ = radiation_matrices(pm, om, rho=float(hull.rho_w), g0=float(hull.g0),
                                           n_jobs=n_jobs, store=store, mapper=mapper)  # fmt: skip
    return paper_signs(hull, pm, om, added, damping)


def paper_signs(
    hull: Hull | MeshHull,
    mesh: PanelMesh,
    omegas: NDArray[np.float64],
    added: NDArray[np.float64],
    damping: NDArray[np.float64],
) -> HullHydrodynamics:
    """Capytaine's matrices (:func:`radiation_matrices`) as the paper's coefficients:
    ``a = A33 + rho_w nabla``, ``b = B33``, ``d = -A35``, ``e = -B35``,
    ``A = A55 + k_yy^2 rho_w nabla``, ``B = B55``, ``D = -A53``, ``E = -B53`` (module
    docstring)."""
    mass = float(hull.rho_w) * hull.volume  # type: ignore[arg-type]
    inertia = float(hull.k_yy) ** 2 * mass  # type: ignore[arg-type]
    return HullHydrodynamics(
        omega=omegas,
        a=added[..., 0, 0] + mass,
        b=damping[..., 0, 0],
        d=-added[..., 0, 1],
        e=-damping[..., 0, 1],
        A=added[..., 1, 1] + inertia,
        B=damping[..., 1, 1],
        D=-added[..., 1, 0],
        E=-damping[..., 1, 0],
        hull=hull,
        method="bem",
        panels=mesh.panels,
        lid_panels=mesh.lid_panels,
    )


@dataclass(frozen=True, eq=False)
class PanelCoefficients(HullCoefficients):
    """The twelve coefficients of a hull by the panel code, and how they were obtained.

    Attributes
    ----------
    ship, frequency, omega_heave, omega_pitch, iterations_heave, iterations_pitch, iterations,
    Lg, Lg_from_lcb, displacement, volume, k_yy : as :class:`HullCoefficients`
    panels, lid_panels : the mesh's panel counts (hull both sides; lid)
    solved : frequencies solved by this call (the rest came from the store)
    heave, pitch : the hull's hydrodynamics at ``omega_heave`` and at ``omega_pitch``
    """

    method: ClassVar[str] = "bem"

    panels: int
    lid_panels: int
    solved: int
    heave: HullHydrodynamics
    pitch: HullHydrodynamics
