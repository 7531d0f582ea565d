"""One seam for a hull's hydrodynamics: the method (strip theory or the panel code) chosen.

- :func:`hydrodynamics`: ``a, b, d, e, A, B, D, E`` over a frequency grid (``omega = inf``
  allowed), :class:`~shipmodel.hydro.results.HullHydrodynamics`;
- :func:`coefficients`: the twelve constant coefficients of eqs. (1)-(2) by the frequency
  rule (docs/model.md, "Which frequency"): each row at its own natural frequency (the fixed
  points ``w_z^2 = c / a(w_z)``, ``w_t^2 = C / A(w_t)``), a given frequency for both rows, or
  the high-frequency limit. Strip theory keeps :func:`~shipmodel.hydro.strip.strip_coefficients`
  exactly; the panel code iterates the same fixed points by the secant method (each
  evaluation a panel-code solve), the heave and the pitch rows side by side so that their
  solves run in parallel.

The hydrostatic ``c, g = G, C`` are the hull's waterplane integrals whatever the method.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..parameters import ParameterError, ShipParameters
from . import bem as _bem
from .mesh import MeshHull
from .results import HullCoefficients, HullHydrodynamics, frequency_rule
from .strip import Hull, StripError, added_mass_damping, strip_coefficients
from .strip import _stiffness as _strip_stiffness

__all__ = ["METHODS", "coefficients", "hydrodynamics", "stiffness"]

#: The methods of :func:`hydrodynamics` and :func:`coefficients`.
METHODS = ("strip", "bem")
#: Options the panel code takes (:func:`shipmodel.hydro.bem.bem_hydrodynamics`).
BEM_OPTIONS = ("panels", "panel_size", "lid", "n_jobs", "store", "mesh", "mapper")
#: Relative change of the natural-frequency fixed point at which the panel code stops, and
#: its most solves per row.
BEM_TOL, BEM_MAX_ITER = 1e-10, 60


def _method(method: str, hull: Any, options: dict[str, Any]) -> None:
    if method not in METHODS:
        raise ParameterError("method", method, f"expected one of {list(METHODS)}")
    if not isinstance(hull, Hull | MeshHull):
        raise ParameterError("hull", type(hull).__name__, "expected a Hull or a MeshHull")
    if method == "strip":
        if isinstance(hull, MeshHull):
            raise ParameterError(
                "method", method, "a hull given by its mesh has no sections: use method 'bem'"
            )
        if options:
            key = sorted(options)[0]
            raise ParameterError(key, options[key], "strip theory takes no options")
    else:
        unknown = sorted(set(options) - set(BEM_OPTIONS))
        if unknown:
            raise ParameterError(
                unknown[0], options[unknown[0]], f"the panel code's options are {list(BEM_OPTIONS)}"
            )


def hydrodynamics(
    hull: Hull | MeshHull, omegas: ArrayLike, method: str = "strip", **options: Any
) -> HullHydrodynamics:
    """The hull's ``a, b, d, e, A, B, D, E`` at each frequency, by strip theory (eq. 3) or the
    panel code.

    Parameters
    ----------
    hull : a :class:`~shipmodel.hydro.strip.Hull` (stations and sections) or a
        :class:`~shipmodel.hydro.mesh.MeshHull` (a mesh; panel code only)
    omegas : frequencies [rad/s], each > 0, ``np.inf`` allowed (the high-frequency limit:
        strip theory's closed form, the panel code's infinite-frequency solve)
    method : ``"strip"`` (:func:`~shipmodel.hydro.strip.added_mass_damping`) or ``"bem"``
        (:func:`~shipmodel.hydro.bem.bem_hydrodynamics`)
    **options : the panel code's: ``panels`` or ``panel_size`` (the mesh's resolution),
        ``lid`` (default ``True``), ``n_jobs`` (worker processes, default 1), ``store`` (a
        :class:`~shipmodel.hydro.bem.HydroStore` keeping solutions between calls), ``mesh``
        (a prebuilt :class:`~shipmodel.hydro.mesh.PanelMesh`), ``mapper`` (spreads the
        frequencies over processes instead of ``n_jobs``,
        :func:`~shipmodel.hydro.bem.radiation_matrices`); strip theory takes none

    Returns
    -------
    HullHydrodynamics
        in the paper's signs, ``a`` and ``A`` including the hull's own inertia.

    Raises
    ------
    ParameterError
        an unknown method or option, a mesh hull with strip theory, a bad frequency.
    BemUnavailable
        ``method="bem"`` without the optional extra ``bem`` (an ``ImportError``).
    """
    _method(method, hull, options)
    if method == "strip":
        return added_mass_damping(hull, omegas)  # type: ignore[arg-type]
    return _bem.bem_hydrodynamics(hull, omegas, **options)


def stiffness(hull: Hull | MeshHull) -> tuple[float, float, float]:
    """``c, g (= G), C`` of eq. (3): the waterplane's integrals (a ``Hull``'s by its stations,
    a ``MeshHull``'s by its mesh) [force/length, force, force*length]."""
    if isinstance(hull, MeshHull):
        return hull.stiffness()
    return _strip_stiffness(hull)


def _ship(hull: Hull | MeshHull, row_z: HullHydrodynamics, row_t: HullHydrodynamics
          ) -> ShipParameters:  # fmt: skip
    c, g, C = stiffness(hull)
    return ShipParameters(
        a=float(row_z.a), b=float(row_z.b), c=c, d=float(row_z.d), e=float(row_z.e), g=g,
        A=float(row_t.A), B=float(row_t.B), C=C, D=float(row_t.D), E=float(row_t.E), G=g,
        L=float(hull.L), Lg=float(hull.lg), g0=float(hull.g0),  # type: ignore[arg-type]
        displacement=float(hull.displacement), units=hull.units,
    )  # fmt: skip


def _natural_pair(
    stiff: tuple[float, float], evaluate: Any, inf_inertia: tuple[float, float]
) -> tuple[list[float], list[int]]:
    """The heave and pitch fixed points ``w^2 = k / I(w)`` side by side, by the secant method
    on ``f(w) = sqrt(k / I(w)) - w`` from ``w0 = sqrt(k / I(inf))`` (the first step the plain
    iteration), to a relative residual below :data:`BEM_TOL`. ``evaluate(ws)`` returns the two
    rows' inertias ``(a, A)`` at each frequency of ``ws`` (one parallel solve for both rows).
    Returns the frequencies and each row's number of evaluations."""
    rows = ("heave", "pitch")
    w_prev = [math.sqrt(k / i) for k, i in zip(stiff, inf_inertia, strict=True)]
    f_prev: list[float | None] = [None, None]
    w_cur = list(w_prev)
    done = [False, False]
    count = [0, 0]
    history: list[list[float]] = [[w] for w in w_prev]
    for _ in range(BEM_MAX_ITER):
        ask = [w_cur[r] for r in range(2) if not done[r]]
        values = evaluate(ask)
        for r in range(2):
            if done[r]:
                continue
            inertia = values[w_cur[r]][r]
            count[r] += 1
            f = math.sqrt(stiff[r] / inertia) - w_cur[r]
            if abs(f) <= BEM_TOL * w_cur[r]:
                done[r] = True
                continue
            fp = f_prev[r]
            step = f if fp is None or f == fp else -f * (w_cur[r] - w_prev[r]) / (f - fp)
            w_prev[r], f_prev[r] = w_cur[r], f
            w_cur[r] = w_cur[r] + step if w_cur[r] + step > 0 else 0.5 * w_cur[r]
            history[r].append(w_cur[r])
        if all(done):
            return w_cur, count
    r = done.index(False)
    raise StripError(
        f"the {rows[r]} natural frequency did not converge in {BEM_MAX_ITER} panel-code solves "
        f"(last iterates {history[r][-3:]} rad/s)"
    )


def coefficients(
    hull: Hull | MeshHull,
    frequency: float | str = "natural",
    method: str = "strip",
    **options: Any,
) -> HullCoefficients:
    """The twelve coefficients of eqs. (1)-(2) from the hull, by the frequency rule.

    ``c, g = G, C``: the waterplane's integrals (:func:`stiffness`); ``a, b, d, e`` from
    :func:`hydrodynamics` at the heave row's frequency, ``A, B, D, E`` at the pitch row's.

    Parameters
    ----------
    hull : the hull
    frequency : ``"natural"`` (default): each row at its own natural frequency, the fixed
        points ``w_z^2 = c / a(w_z)``, ``w_t^2 = C / A(w_t)`` (strip theory: plain iteration
        to 1e-12; the panel code: secant iteration to a residual below 1e-10, relative); a
        number > 0 [rad/s] for both rows; ``"inf"`` or ``math.inf`` (``b = e = B = E = 0``)
    method : ``"strip"`` or ``"bem"``
    **options : as :func:`hydrodynamics`

    Returns
    -------
    HullCoefficients
        :class:`~shipmodel.hydro.strip.StripCoefficients` (strip theory, exactly
        :func:`~shipmodel.hydro.strip.strip_coefficients`) or
        :class:`~shipmodel.hydro.bem.PanelCoefficients`.

    Raises
    ------
    ParameterError
        as :func:`hydrodynamics`; a bad ``frequency``; coefficients that are no valid ship.
    StripError
        the fixed point did not converge.
    BemUnavailable
        ``method="bem"`` without the optional extra.
    """
    _method(method, hull, options)
    if method == "strip":
        return strip_coefficients(hull, frequency)  # type: ignore[arg-type]
    rule = frequency_rule(frequency)
    c, _, C = stiffness(hull)
    opts = dict(options)
    mesh = opts.pop("mesh", None)
    if mesh is None:
        mesh = _bem.panel_mesh(hull, panels=opts.pop("panels", None),
                               panel_size=opts.pop("panel_size", None),
                               lid=opts.pop("lid", True))  # fmt: skip
    else:
        for k in ("panels", "panel_size", "lid"):
            opts.pop(k, None)
    store = opts.pop("store", None) or _bem.MemoryStore()
    n_jobs = opts.pop("n_jobs", 1)
    mapper = opts.pop("mapper", None)
    solved = 0

    def solve(ws: list[float]) -> HullHydrodynamics:
        nonlocal solved
        om = np.asarray(ws, dtype=float)
        added, damping, n = _bem.radiation_matrices(
            mesh, om, rho=float(hull.rho_w), g0=float(hull.g0), n_jobs=n_jobs, store=store,
            mapper=mapper,
        )  # type: ignore[arg-type]
        solved += n
        return _bem.paper_signs(hull, mesh, om, added, damping)

    it_z = it_t = 0
    if rule == "natural":
        hinf = solve([math.inf])

        def evaluate(ws: list[float]) -> dict[float, tuple[float, float]]:
            hd = solve(ws)
            return {w: (float(a), float(A)) for w, a, A in zip(ws, hd.a, hd.A, strict=True)}

        (w_z, w_t), (it_z, it_t) = _natural_pair((c, C), evaluate,
                                                 (float(hinf.a[0]), float(hinf.A[0])))  # fmt: skip
    elif rule == "inf":
        w_z = w_t = math.inf
    else:
        w_z = w_t = float(frequency)
    hd = solve([w_z, w_t])
    row_z = _take(hd, 0)
    row_t = _take(hd, 1)
    return _bem.PanelCoefficients(
        ship=_ship(hull, row_z, row_t), frequency=rule, omega_heave=w_z, omega_pitch=w_t,
        iterations_heave=it_z, iterations_pitch=it_t, iterations=max(it_z, it_t),
        Lg=float(hull.lg), Lg_from_lcb=bool(hull.lg_from_lcb),
        displacement=float(hull.displacement), volume=float(hull.volume),
        k_yy=float(hull.k_yy),  # type: ignore[arg-type]
        panels=hd.panels, lid_panels=hd.lid_panels, solved=solved, heave=row_z, pitch=row_t,
    )  # fmt: skip


def _take(hd: HullHydrodynamics, i: int) -> HullHydrodynamics:
    """The ``i``-th frequency of a grid as a one-frequency grid (0-d arrays)."""
    return HullHydrodynamics(
        omega=hd.omega[i], a=hd.a[i], b=hd.b[i], d=hd.d[i], e=hd.e[i], A=hd.A[i], B=hd.B[i],
        D=hd.D[i], E=hd.E[i], hull=hd.hull, method=hd.method, panels=hd.panels,
        lid_panels=hd.lid_panels,
    )  # fmt: skip
