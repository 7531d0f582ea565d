"""Frequency-dependent radiation: the Cummins equation (docs/model.md, "Frequency-dependent
radiation"; not in the paper).

The paper freezes the hydrodynamic inertia and damping at one frequency. The time-domain model
of a hull whose radiation force depends on the history of its motion (Cummins 1962, Ogilvie
1964) is

    (Mb + Ah_inf) q'' + int_0^t Kr(t - s) q'(s) ds + K q = F(t)

with ``Mb`` the body's own inertia, ``Ah(w)``, ``Bh(w)`` the hydrodynamic added inertia and
damping matrices (2x2, the paper's signs: ``Ah = [[a - rho nabla, -d], [-D, A - k_yy^2 rho
nabla]]``, ``Bh = [[b, -e], [-E, B]]``), and

    Kr(t) = (2/pi) int_0^inf Bh(w) cos(w t) dw                (the retardation function)
    Kr^(w) = int_0^inf Kr(t) exp(-i w t) dt = Bh(w) + i w (Ah(w) - Ah_inf).

This module holds the pure parts: the frequency data of a hull (:class:`RadiationData`, from
strip theory's :class:`~shipmodel.strip.HullHydrodynamics` or a table), the retardation
function (:func:`retardation`), a state-space realisation ``Kr(t) ~ Cr exp(Ar t) Br`` fitted
to ``Kr^(w)`` (:func:`fit_state_space`) and the model a solver takes (:class:`RadiationModel`):
the memory integral becomes the states ``xr' = Ar xr + Br q'``, ``mu = Cr xr``, ``xr(0) = 0``.

Only ``Mb + Ah_inf`` and ``Ah(w) - Ah_inf`` enter the dynamics: ``Mb`` (from the hull, or given
with a table) only splits the tabulated inertia into the body's and the water's for reports.

The fit. A common-pole rational fit of the 2x2 ``Kr^(i w)`` by vector fitting (Gustavsen and
Semlyen 1999, with Gustavsen's 2006 relaxation), written here with numpy and scipy.linalg
(scipy has no rational fitting): strictly proper (``Kr(0)`` finite), ``Kr^(0) = 0`` imposed
(a hull at zero speed radiates no wave at zero frequency), unstable poles reflected into the
left half plane, residues by weighted least squares such that the residual is the error of
``Bh`` and of ``Ah - Ah_inf`` scaled as :func:`fit_errors` measures it. A fit within its
tolerances whose damping dips below zero somewhere is made passive by perturbing its residues
as little as the weighted error allows (Gustavsen and Semlyen 2001), a least-squares problem
with linear inequality constraints solved through ``scipy.optimize.nnls`` (Lawson and Hanson).
The number of poles is raised from 2 until the fit meets its tolerances and is passive; a real
realisation (2x2 blocks for complex poles, each residue's rank as its states) follows in
closed form.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import interpolate, linalg, optimize

from .model import natural_frequencies
from .parameters import ParameterError
from .strip import Hull, HullHydrodynamics, strip_coefficients

__all__ = [
    "COLUMNS",
    "DATA_CHECKS",
    "DEFAULT_FIT",
    "FREQUENCY_GRID",
    "FitDiagnostics",
    "RadiationData",
    "RadiationDataError",
    "RadiationFitError",
    "RadiationModel",
    "Realisation",
    "default_frequencies",
    "fit_errors",
    "fit_state_space",
    "radiation_data",
    "radiation_data_from_table",
    "radiation_model",
    "retardation",
    "kernel_time_grid",
]

Array = NDArray[np.float64]

#: The defaults of the fit (:func:`fit_state_space`): worst relative errors of ``Bh`` and of
#: ``Ah - Ah_inf`` over the data's frequencies (scaled as :func:`fit_errors` says), the largest
#: realisation order (states), the passivity tolerance (the smallest eigenvalue of the fit's
#: scaled damping matrix at any frequency may not fall below ``-passivity_tol``) and the
#: number of pole relocations of vector fitting per order.
DEFAULT_FIT: dict[str, float | int] = {
    "tol_damping": 0.02,
    "tol_added_mass": 0.02,
    "max_order": 24,
    "passivity_tol": 1.0e-6,
    "iterations": 30,
}

#: Checks of the data (:meth:`RadiationData.validate`): the fewest finite frequencies; the
#: largest ratio of a frequency step to the median of the (up to six) steps around it (a gap);
#: how far the damping at the highest frequency may stay above zero, relative to its peak (the
#: retardation function truncates the data there); how far below zero any eigenvalue of the
#: scaled damping matrix may fall (numerical noise of a panel code).
DATA_CHECKS: dict[str, float] = {
    "min_frequencies": 8,
    "max_step_ratio": 3.0,
    "tail_tolerance": 0.02,
    "negative_tolerance": 1.0e-6,
}

#: Entries of ``Ah`` and ``Bh`` by the columns of a table (paper's signs: ``Ah12 = -d``).
_INERTIA_KEYS = (("a", "d"), ("D", "A"))
_DAMPING_KEYS = (("b", "e"), ("E", "B"))
_SIGNS = np.array([[1.0, -1.0], [-1.0, 1.0]])
COLUMNS = ("omega", "a", "b", "d", "e", "A", "B", "D", "E")


class RadiationDataError(ParameterError):
    """Frequency data that cannot make a radiation model: ``key`` names the table column (or
    the field), ``value`` the offending value, and the message says where and why."""


class RadiationFitError(ParameterError):
    """No realisation up to the largest order meets the fit's tolerances (``key`` names the
    setting to change)."""


# --------------------------------------------------------------------------------------------
# The data
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class RadiationData:
    """A hull's hydrodynamic inertia and damping over frequency, split as the Cummins equation
    needs them.

    Attributes
    ----------
    omega : finite frequencies [rad/s], > 0, strictly increasing, shape ``(n,)``
    Ah : added inertia ``[[a - m_b, -d], [-D, A - I_b]]`` at each frequency, ``(n, 2, 2)``
        [mass, mass*length; mass*length, mass*length^2]
    Bh : damping ``[[b, -e], [-E, B]]``, ``(n, 2, 2)`` [force*time/length, force*time;
        force*time, force*time*length]
    Ah_inf : the added inertia at infinite frequency, ``(2, 2)`` (same units as ``Ah``)
    Mb : the body's own inertia ``diag(m_b, I_b)`` about G, ``(2, 2)`` [mass, mass*length^2]
    source : a label for messages (the table's file, or the hull)

    ``Mb + Ah_inf`` is the inertia of the Cummins equation, ``Mb + Ah(w)`` the paper's inertia
    matrix at ``w``. Structural checks (shapes, finite values, increasing frequencies) are made
    here; the physical ones (gaps, negative damping, the decay of the damping) by
    :meth:`validate`, which :func:`radiation_model` calls.
    """

    omega: Array
    Ah: Array
    Bh: Array
    Ah_inf: Array
    Mb: Array
    source: str = "table"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for key, shape in (("omega", (-1,)), ("Ah", (-1, 2, 2)), ("Bh", (-1, 2, 2)),
                           ("Ah_inf", (2, 2)), ("Mb", (2, 2))):  # fmt: skip
            arr = np.array(getattr(self, key), dtype=float)
            fits = arr.ndim == len(shape) and all(
                s in (-1, n) for s, n in zip(shape, arr.shape, strict=True)
            )
            if not fits:
                raise RadiationDataError(key, arr.shape, f"{self.source}: expected shape {shape}")
            arr.setflags(write=False)
            set_(self, key, arr)
        n = self.omega.size
        if self.Ah.shape[0] != n or self.Bh.shape[0] != n:
            raise RadiationDataError("omega", n, f"{self.source}: Ah and Bh need one row each")
        bad = ~(np.isfinite(self.omega) & (self.omega > 0))
        if np.any(bad):
            raise RadiationDataError(
                "omega", float(self.omega[bad][0]),
                f"{self.source}: finite frequencies must be > 0 [rad/s] (the row at omega = inf "
                "is Ah_inf; Bh(0) = 0 is assumed, so no row at omega = 0 is needed)",
            )  # fmt: skip
        steps = np.diff(self.omega)
        if np.any(steps <= 0):
            i = int(np.flatnonzero(steps <= 0)[0])
            raise RadiationDataError(
                "omega", float(self.omega[i + 1]),
                f"{self.source}: frequencies must be strictly increasing (row {i + 1} after "
                f"omega={self.omega[i]!r})",
            )  # fmt: skip
        for keys, arr in ((_INERTIA_KEYS, self.Ah), (_DAMPING_KEYS, self.Bh)):
            bad_rows = ~np.isfinite(arr)
            if np.any(bad_rows):
                k, i, j = (int(x) for x in np.argwhere(bad_rows)[0])
                raise RadiationDataError(
                    keys[i][j], float(arr[k, i, j]),
                    f"{self.source}: not finite at omega={self.omega[k]!r} rad/s",
                )  # fmt: skip
        for key, keys in (("Ah_inf", _INERTIA_KEYS), ("Mb", (("m_b", "-"), ("-", "I_b")))):
            arr = getattr(self, key)
            if not np.all(np.isfinite(arr)):
                i, j = (int(x) for x in np.argwhere(~np.isfinite(arr))[0])
                raise RadiationDataError(keys[i][j], float(arr[i, j]),
                                         f"{self.source}: not finite at omega = inf")  # fmt: skip

    @property
    def M_inf(self) -> Array:
        """``Mb + Ah_inf``: the inertia of the Cummins equation [as ``Ah``]."""
        return self.Mb + self.Ah_inf

    @property
    def kernel_hat(self) -> NDArray[np.complex128]:
        """``Kr^(w) = Bh(w) + i w (Ah(w) - Ah_inf)`` at :attr:`omega`, ``(n, 2, 2)``."""
        return self.Bh + 1j * self.omega[:, None, None] * (self.Ah - self.Ah_inf)

    def scales(self) -> tuple[Array, Array]:
        """The scales of the relative errors: ``sB_i = max_w |Bh_ii|``, ``sA_i = max_w |Ah_ii -
        Ah_inf_ii|`` over the data [units of the diagonal entries]. An entry ``(i, j)`` is
        measured against ``sqrt(s_i s_j)``, which makes every error independent of the unit
        system and of the choice of heave and pitch units."""
        sb = np.max(np.abs(np.diagonal(self.Bh, axis1=1, axis2=2)), axis=0)
        sa = np.max(np.abs(np.diagonal(self.Ah - self.Ah_inf, axis1=1, axis2=2)), axis=0)
        return _floor(sb), _floor(sa)

    def validate(self, **checks: float) -> RadiationData:
        """Raise :class:`RadiationDataError` unless the data can make a radiation model;
        returns ``self``. Checks (defaults :data:`DATA_CHECKS`, overridden by keyword):

        - at least ``min_frequencies`` finite frequencies;
        - no gap: no frequency step more than ``max_step_ratio`` times the median of the (up
          to six) steps around it;
        - no negative damping: the smallest eigenvalue of the scaled symmetric damping
          ``S Bh S``, ``S = diag(sB)^-1/2``, not below ``-negative_tolerance`` at any frequency
          (a negative ``b`` or ``B``, or a coupling ``e, E`` too large for ``b B``);
        - the damping has decayed at the highest frequency (the retardation function ends the
          integral there): every scaled entry of ``Bh`` at most ``tail_tolerance``; and the
          data start below the damping's peak;
        - the inertia ``Mb + Ah_inf`` and ``Mb`` positive definite.
        """
        opts = {**DATA_CHECKS, **checks}
        src, w = self.source, self.omega
        if w.size < opts["min_frequencies"]:
            raise RadiationDataError(
                "omega", w.size,
                f"{src}: at least {int(opts['min_frequencies'])} finite frequencies are needed",
            )  # fmt: skip
        _check_gaps(w, opts["max_step_ratio"], src)
        sb, _ = self.scales()
        scale = 1.0 / np.sqrt(sb)
        scaled = self.Bh * scale[None, :, None] * scale[None, None, :]
        sym = 0.5 * (scaled + np.swapaxes(scaled, 1, 2))
        diag = np.diagonal(sym, axis1=1, axis2=2)
        low = np.linalg.eigvalsh(sym)[:, 0]
        bad = np.flatnonzero(low < -opts["negative_tolerance"])
        if bad.size:
            k = int(bad[0])
            i = int(np.argmin(diag[k]))
            key = _DAMPING_KEYS[i][i] if diag[k, i] < -opts["negative_tolerance"] else "e"
            value = (
                float(_SIGNS[i, i] * self.Bh[k, i, i]) if key != "e" else float(-self.Bh[k, 0, 1])
            )
            raise RadiationDataError(
                key, value,
                f"{src}: negative damping at omega={w[k]!r} rad/s (the damping matrix "
                f"[[b, -e], [-E, B]] must be positive semi-definite; its scaled smallest "
                f"eigenvalue is {low[k]:.3g})",
            )  # fmt: skip
        top = float(np.max(np.abs(scaled[-1])))
        if top > opts["tail_tolerance"]:
            raise RadiationDataError(
                "omega", float(w[-1]),
                f"{src}: the damping has not decayed at the highest frequency (it is still "
                f"{100 * top:.3g} % of its peak; at most {100 * opts['tail_tolerance']:.3g} %): "
                "extend the table to higher frequencies",
            )  # fmt: skip
        peak = int(np.argmax(np.trace(scaled, axis1=1, axis2=2)))
        if peak == 0:
            raise RadiationDataError(
                "omega", float(w[0]),
                f"{src}: the damping is largest at the lowest frequency: the data must start "
                "below the damping's peak (extend the table to lower frequencies)",
            )  # fmt: skip
        for key, keys, mat in (("Ah_inf", ("a", "A"), self.M_inf), ("Mb", ("m_b", "I_b"),
                                                                     self.Mb)):  # fmt: skip
            if np.linalg.eigvalsh(0.5 * (mat + mat.T))[0] <= 0:
                raise RadiationDataError(
                    keys[0], float(mat[0, 0]),
                    f"{src}: the inertia {'Mb + Ah_inf' if key == 'Ah_inf' else 'Mb'} "
                    "must be positive definite",
                )  # fmt: skip
        return self

    def interpolants(self) -> tuple[Callable[[ArrayLike], Array], Callable[[ArrayLike], Array]]:
        """``(M(w), Bh(w))``: the total inertia ``Mb + Ah(w)`` and the damping at any frequency
        [rad/s], from cubic splines of the table (``(..., 2, 2)`` for an array ``w``).

        Outside the data: ``Bh`` as :func:`retardation` takes it (to 0 at ``w = 0`` through
        the spline, 0 beyond the last frequency); below the first frequency ``w_1``,
        ``Ah(w) = Ah(w_1) + (2/pi) beta log(w_1 / w)`` with ``beta = Bh(w_1) / w_1``: the
        Hilbert pair of a damping that starts linearly, ``Bh = beta w`` (``Kr^ = -(2/pi) beta
        s log s``), the form of strip theory's 2-D sections; beyond the last frequency ``w_N``,
        ``Ah_inf + (Ah(w_N) - Ah_inf) (w_N / w)^2``, the high-frequency asymptote of a kernel
        with finite ``Kr(0)`` (``w (Ah - Ah_inf) -> -Kr(0) / w``)."""
        w, wn = self.omega, float(self.omega[-1])
        b_spline = _damping_spline(w, self.Bh)
        a_spline = interpolate.CubicSpline(w, self.Ah, axis=0)
        a_top = self.Ah[-1] - self.Ah_inf

        beta = self.Bh[0] / w[0]

        def inertia(omega: ArrayLike) -> Array:
            om = np.asarray(omega, dtype=float)
            out = a_spline(np.clip(om, w[0], wn))
            ratio = (wn / np.maximum(om, wn)) ** 2
            high = (om > wn)[..., None, None]
            out = np.where(high, self.Ah_inf + a_top * ratio[..., None, None], out)
            with np.errstate(divide="ignore"):
                log = np.log(w[0] / np.minimum(om, w[0]))
            return self.Mb + out + (2.0 / np.pi) * beta * log[..., None, None]

        def damping(omega: ArrayLike) -> Array:
            om = np.asarray(omega, dtype=float)
            out = b_spline(np.clip(om, 0.0, wn))
            return np.where((om > wn)[..., None, None], 0.0, out)

        return inertia, damping


def _floor(s: Array) -> Array:
    """Scales with a floor (a dof without any damping would divide by zero)."""
    top = float(np.max(s)) if np.max(s) > 0 else 1.0
    return np.maximum(s, 1e-12 * top)


def _check_gaps(w: Array, max_ratio: float, src: str) -> None:
    steps = np.diff(w)
    n = steps.size
    for k in range(n):
        around = np.r_[steps[max(0, k - 3) : k], steps[k + 1 : k + 4]]
        if around.size and steps[k] > max_ratio * float(np.median(around)):
            raise RadiationDataError(
                "omega", float(w[k + 1]),
                f"{src}: a gap in the frequencies between {w[k]!r} and {w[k + 1]!r} rad/s "
                f"(a step {steps[k] / np.median(around):.3g} times the steps around it; at "
                f"most {max_ratio:g})",
            )  # fmt: skip


#: The default frequency grid of a hull (:func:`default_frequencies`): ``num`` frequencies,
#: geometric, from ``low`` times the lower undamped natural frequency of the hull with its
#: infinite-frequency inertia to ``high`` times the higher, then ``inf``.
FREQUENCY_GRID: dict[str, float] = {"low": 0.2, "high": 8.0, "num": 40}


def default_frequencies(hull: Hull, **grid: float) -> Array:
    """The frequencies [rad/s] at which to tabulate a hull for its radiation model
    (:data:`FREQUENCY_GRID`, overridden by keyword), ending with ``inf``.

    From a fifth of the natural frequencies (where strip theory's damping has fallen to about
    a fifth of its peak and ``Ah - Ah_inf`` grows like ``log(1/w)``) to eight times them (where
    the damping of ship-like sections has decayed far below the data checks' 2 %)."""
    opts = {**FREQUENCY_GRID, **grid}
    w_lo, w_hi = natural_frequencies(strip_coefficients(hull, math.inf).ship)
    num = int(opts["num"])
    return np.r_[np.geomspace(opts["low"] * float(w_lo), opts["high"] * float(w_hi), num), np.inf]


def radiation_data(hydro: HullHydrodynamics) -> RadiationData:
    """The radiation data of a hull from its strip-theory coefficients over frequency.

    ``hydro.omega`` must hold ``np.inf`` (the infinite-frequency added inertia, in closed form
    for Lewis sections) and finite frequencies; ``Mb = diag(rho_w nabla, k_yy^2 rho_w nabla)``
    comes from the hull.

    Raises
    ------
    RadiationDataError
        no ``omega = inf``, or any structural fault of the grid (see :class:`RadiationData`).
    """
    hull = hydro.hull
    mass = float(hull.rho_w * hull.volume)  # type: ignore[operator]
    inertia = float(hull.k_yy**2 * mass)  # type: ignore[operator]
    table = {k: np.asarray(getattr(hydro, k), dtype=float).ravel() for k in COLUMNS}
    return radiation_data_from_table(
        table, body_mass=mass, body_inertia=inertia, source=f"hull {hull.form!r}"
    )


def radiation_data_from_table(
    table: Mapping[str, Any],
    *,
    body_mass: float,
    body_inertia: float,
    source: str = "table",
) -> RadiationData:
    """The radiation data from a table with the columns of ``hull_frequencies.parquet``.

    Parameters
    ----------
    table : a mapping (a dict of arrays, a pandas DataFrame) with the columns ``omega``
        [rad/s] and ``a, b, d, e, A, B, D, E`` in the ship's units and the paper's signs,
        ``a`` and ``A`` including the hull's own inertia; one row at ``omega = inf`` (its
        damping entries are not used and may be NaN); other columns are ignored; rows in any
        order
    body_mass : the hull's mass ``m_b`` [mass], split off ``a``
    body_inertia : the hull's pitch inertia about G ``I_b`` [mass*length^2], split off ``A``
    source : a label for messages (the table's file name)

    Returns
    -------
    RadiationData
        ``Ah = [[a - m_b, -d], [-D, A - I_b]]``, ``Bh = [[b, -e], [-E, B]]``.

    Raises
    ------
    RadiationDataError
        a missing column, no row at ``omega = inf`` (or more than one), a row at
        ``omega <= 0``, repeated frequencies, values that are not finite.
    """
    missing = [c for c in COLUMNS if c not in table]
    if missing:
        raise RadiationDataError(
            missing[0], None, f"{source}: the column is missing (needed: {', '.join(COLUMNS)})"
        )
    try:
        cols = {c: np.asarray(table[c], dtype=float).ravel() for c in COLUMNS}
    except (TypeError, ValueError):
        raise RadiationDataError("omega", None, f"{source}: the columns must be numbers") from None
    w = cols["omega"]
    if np.any(np.isnan(w)):
        raise RadiationDataError("omega", math.nan, f"{source}: a frequency is missing (NaN)")
    inf_rows = np.flatnonzero(np.isposinf(w))
    if inf_rows.size != 1:
        raise RadiationDataError(
            "omega", "inf",
            f"{source}: exactly one row at omega = inf is required (the infinite-frequency "
            f"added inertia), found {inf_rows.size}",
        )  # fmt: skip
    for key, value in (("body_mass", body_mass), ("body_inertia", body_inertia)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise RadiationDataError(key, value, f"{source}: must be a finite number > 0")
    fin = np.flatnonzero(~np.isposinf(w))
    order = fin[np.argsort(w[fin], kind="stable")]
    ws = w[order]
    dup = np.flatnonzero(np.diff(ws) == 0)
    if dup.size:
        raise RadiationDataError(
            "omega", float(ws[dup[0]]), f"{source}: the frequency appears more than once"
        )

    def matrix(keys: tuple[tuple[str, str], ...], rows: NDArray[np.int_]) -> Array:
        return np.stack(
            [np.stack([_SIGNS[i, j] * cols[keys[i][j]][rows] for j in range(2)], -1)
             for i in range(2)], -2,
        )  # fmt: skip

    mb = np.diag([float(body_mass), float(body_inertia)])
    i_inf = inf_rows[:1]
    return RadiationData(
        omega=ws,
        Ah=matrix(_INERTIA_KEYS, order) - mb,
        Bh=matrix(_DAMPING_KEYS, order),
        Ah_inf=matrix(_INERTIA_KEYS, i_inf)[0] - mb,
        Mb=mb,
        source=source,
    )


# --------------------------------------------------------------------------------------------
# The retardation function
# --------------------------------------------------------------------------------------------

#: Gauss-Legendre points per sub-interval of the cosine transform, and the largest phase
#: ``t_max * h`` across a sub-interval: 16 points are exact for polynomials of degree 31, so
#: they integrate ``cubic * cos`` over a phase of 4 rad to about ``4^28 / 28!``, 2e-13 of the
#: integrand (the first Taylor term of the cosine they miss).
_GAUSS_POINTS = 16
_MAX_PHASE = 4.0
_CHUNK = 1 << 22  # entries of the (t, node) cosine matrix per block (32 MiB)


def _damping_spline(omega: Array, Bh: Array) -> interpolate.CubicSpline:
    """Cubic spline of ``Bh`` through ``(0, 0)`` and the data (not-a-knot ends)."""
    x = np.r_[0.0, omega]
    y = np.concatenate([np.zeros((1,) + Bh.shape[1:]), Bh], axis=0)
    return interpolate.CubicSpline(x, y, axis=0)


def _nodes(omega: Array, t_max: float) -> tuple[Array, Array]:
    """Gauss-Legendre nodes [rad/s] and weights over ``[0, omega[-1]]``, each interval of the
    grid cut into sub-intervals of phase ``t_max * h <= _MAX_PHASE``."""
    x = np.r_[0.0, omega]
    h = np.diff(x)
    parts = np.maximum(1, np.ceil(t_max * h / _MAX_PHASE)).astype(int)
    edges = np.concatenate(
        [np.linspace(x[k], x[k + 1], parts[k] + 1)[:-1] for k in range(h.size)] + [x[-1:]]
    )
    g, gw = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
    lo, width = edges[:-1, None], np.diff(edges)[:, None]
    return (lo + 0.5 * width * (g + 1.0)).ravel(), (0.5 * width * gw).ravel()


def _cosine_transform(nodes: Array, weights: Array, values: Array, t: Array) -> Array:
    """``sum_j weights_j values_j cos(nodes_j t)`` for each ``t`` (values ``(n, ...)``)."""
    flat = values.reshape(values.shape[0], -1) * weights[:, None]
    out = np.empty((t.size, flat.shape[1]))
    step = max(1, _CHUNK // max(1, nodes.size))
    for lo in range(0, t.size, step):
        tt = t[lo : lo + step]
        out[lo : lo + step] = np.cos(np.multiply.outer(tt, nodes)) @ flat
    return out.reshape((t.size,) + values.shape[1:])


def retardation(omega: ArrayLike, Bh: ArrayLike, t: ArrayLike) -> Array:
    """The retardation function ``Kr(t) = (2/pi) int_0^inf Bh(w) cos(w t) dw`` of tabulated
    damping.

    ``Bh`` is interpolated by a cubic spline (not-a-knot) through ``Bh(0) = 0`` and the data,
    and the cosine transform of the spline is integrated by Gauss-Legendre quadrature (16 points
    on sub-intervals of phase at most 4 rad at the largest ``t``): exact for the spline to about
    1e-13, so the error is the spline's, ``O(h^4)`` in the frequency step ``h``.

    The tails. Below the first frequency the spline runs through ``Bh(0) = 0``: a hull at zero
    speed radiates no wave at zero frequency (strip theory's damping falls linearly to 0, a
    panel code's faster). Above the last frequency ``w_N`` the damping is taken as 0: the
    integral is truncated there, which is accurate when ``Bh`` has decayed (the data checks of
    :meth:`RadiationData.validate` require it to have fallen to 2 % of its peak); a residual
    ``Bh(w_N)`` leaves a ripple of at most ``(2/pi) |Bh(w_N)| / t`` in ``Kr``.

    Parameters
    ----------
    omega : finite frequencies [rad/s], > 0, increasing, shape ``(n,)``
    Bh : damping at those frequencies, shape ``(n, ...)`` (``(n, 2, 2)`` for a hull)
        [force*time/length for heave, ...]
    t : times [s], >= 0

    Returns
    -------
    Kr : ``(len(t), ...)`` [damping unit / s]
    """
    w = np.asarray(omega, dtype=float)
    b = np.asarray(Bh, dtype=float)
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    if w.ndim != 1 or b.shape[0] != w.size:
        raise ValueError(f"retardation: Bh has {b.shape[0]} rows for {w.size} frequencies")
    if np.any(~np.isfinite(w)) or np.any(w <= 0) or np.any(np.diff(w) <= 0):
        raise ValueError("retardation: omega must be finite, > 0 and strictly increasing")
    if np.any(~(tt >= 0)):
        raise ValueError("retardation: t must be >= 0")
    nodes, weights = _nodes(w, float(np.max(tt)) if tt.size else 0.0)
    values = _damping_spline(w, b)(nodes)
    return (2.0 / np.pi) * _cosine_transform(nodes, weights, values, tt)


def kernel_time_grid(data: RadiationData, n: int = 201) -> Array:
    """The times [s] on which the fit's ``R^2`` on ``Kr`` is measured: ``n`` points from 0 to
    ten periods of the damping's peak frequency (the frequency of the largest trace of the
    scaled ``Bh``)."""
    sb, _ = data.scales()
    tr = np.einsum("kii->k", data.Bh / np.sqrt(np.outer(sb, sb))[None])
    w_peak = float(data.omega[int(np.argmax(tr))])
    return np.linspace(0.0, 10.0 * 2.0 * np.pi / w_peak, n)


# --------------------------------------------------------------------------------------------
# Realisations
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Realisation:
    """A state-space model of a retardation function: ``Kr(t) = Cr exp(Ar t) Br``.

    Attributes
    ----------
    Ar : ``(n, n)`` [1/s]
    Br : ``(n, 2)`` (input: ``q' = [z', theta']``)
    Cr : ``(2, n)`` (output: the memory force and moment ``mu = Cr xr``)

    The units of ``Br`` and ``Cr`` split the kernel's between them; only ``Cr Br`` products
    are physical.
    """

    Ar: Array
    Br: Array
    Cr: Array

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for key in ("Ar", "Br", "Cr"):
            arr = np.array(getattr(self, key), dtype=float)
            arr.setflags(write=False)
            set_(self, key, arr)
        n = self.Ar.shape[0]
        if (
            self.Ar.shape != (n, n)
            or self.Br.shape != (n, 2)
            or self.Cr.shape != (2, n)
            or not all(np.all(np.isfinite(m)) for m in (self.Ar, self.Br, self.Cr))
        ):
            raise ValueError(
                f"a realisation needs finite Ar (n, n), Br (n, 2), Cr (2, n); got "
                f"{self.Ar.shape}, {self.Br.shape}, {self.Cr.shape}"
            )

    @property
    def order(self) -> int:
        """The number of states ``n``."""
        return int(self.Ar.shape[0])

    @property
    def poles(self) -> NDArray[np.complex128]:
        """Eigenvalues of ``Ar`` [1/s], sorted by imaginary part, then real part."""
        ev = np.linalg.eigvals(self.Ar) if self.order else np.zeros(0, complex)
        return ev[np.lexsort((ev.real, ev.imag))]

    def kernel(self, t: ArrayLike) -> Array:
        """``Kr(t) = Cr exp(Ar t) Br`` [damping unit / s], ``(len(t), 2, 2)``."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        if self.order == 0:
            return np.zeros((tt.size, 2, 2))
        lam, vec = np.linalg.eig(self.Ar)
        if np.linalg.cond(vec) < 1e8:  # diagonalisable, well conditioned: modal sum
            left = self.Cr @ vec  # (2, n)
            right = np.linalg.solve(vec, self.Br)  # (n, 2)
            e = np.exp(np.multiply.outer(tt, lam))  # (T, n)
            return np.einsum("in,tn,nj->tij", left, e, right).real
        e = linalg.expm(tt[:, None, None] * self.Ar[None])
        return self.Cr[None] @ e @ self.Br[None]

    def frequency_response(self, omega: ArrayLike) -> NDArray[np.complex128]:
        """``Kr^(w) = Cr (i w I - Ar)^-1 Br``, ``(len(omega), 2, 2)``: its real part is the
        fit's damping, its imaginary part ``w (Ah(w) - Ah_inf)``."""
        om = np.atleast_1d(np.asarray(omega, dtype=float))
        if self.order == 0:
            return np.zeros((om.size, 2, 2), complex)
        lam, vec = np.linalg.eig(self.Ar)
        if np.linalg.cond(vec) < 1e8:  # diagonalisable, well conditioned: modal sum
            left = self.Cr @ vec
            right = np.linalg.solve(vec, self.Br)
            inv = 1.0 / (1j * om[:, None] - lam[None, :])
            return np.einsum("in,tn,nj->tij", left, inv, right)
        eye = np.eye(self.order)
        lhs = 1j * om[:, None, None] * eye[None] - self.Ar[None]
        x = np.linalg.solve(lhs, np.broadcast_to(self.Br.astype(complex), (om.size,) +
                                                  self.Br.shape))  # fmt: skip
        return self.Cr[None] @ x


@dataclass(frozen=True)
class FitDiagnostics:
    """How well a realisation represents the data (:func:`fit_errors`).

    Attributes
    ----------
    order : states of the realisation
    n_poles : distinct poles of the rational fit (a complex pair counts two)
    r2 : coefficient of determination of the fit's ``Kr(t)`` against the data's
        (:func:`retardation`) on :func:`kernel_time_grid`, entries scaled as the errors [-]
    err_damping : worst relative error of ``Bh`` over the data's frequencies [-]
    omega_err_damping : where [rad/s]
    err_added_mass : worst relative error of ``Ah - Ah_inf`` [-]
    omega_err_added_mass : where [rad/s]
    stable : every pole in the open left half plane
    max_pole_real : the largest real part of a pole [1/s]
    passive : the fit's damping positive semi-definite at every frequency checked (its scaled
        smallest eigenvalue not below ``-passivity_tol``)
    passivity_margin : that smallest eigenvalue [-] (scaled: ``S Bh_fit S``)
    omega_passivity : where [rad/s]
    tol_damping, tol_added_mass, passivity_tol : the tolerances the fit was asked to meet [-]
    """

    order: int
    n_poles: int
    r2: float
    err_damping: float
    omega_err_damping: float
    err_added_mass: float
    omega_err_added_mass: float
    stable: bool
    max_pole_real: float
    passive: bool
    passivity_margin: float
    omega_passivity: float
    tol_damping: float
    tol_added_mass: float
    passivity_tol: float

    @property
    def meets_tolerances(self) -> bool:
        """Stable, passive, and both errors within their tolerances."""
        return (
            self.stable
            and self.passive
            and self.err_damping <= self.tol_damping
            and self.err_added_mass <= self.tol_added_mass
        )

    def as_dict(self) -> dict[str, float | int | bool]:
        """Every field by name, for tables."""
        return {f: getattr(self, f) for f in self.__dataclass_fields__}


def _scaled(x: NDArray, s: Array) -> NDArray:
    r = 1.0 / np.sqrt(s)
    return x * r[None, :, None] * r[None, None, :]


def _passivity_grid(omega: Array) -> Array:
    """The data's frequencies and a log grid three decades beyond them on both sides."""
    lo, hi = float(omega[0]), float(omega[-1])
    return np.unique(np.r_[omega, np.geomspace(lo * 1e-3, hi * 1e3, 1200)])


def _passivity(damping: Callable[[Array], NDArray], omega: Array, sb: Array) -> tuple[float, float]:
    """Smallest eigenvalue of the scaled symmetric damping of a fit, and where."""
    grid = _passivity_grid(omega)
    b = _scaled(damping(grid), sb)
    low = np.linalg.eigvalsh(0.5 * (b + np.swapaxes(b, 1, 2)))[:, 0]
    k = int(np.argmin(low))
    return float(low[k]), float(grid[k])


def fit_errors(
    data: RadiationData,
    realisation: Realisation,
    *,
    t: ArrayLike | None = None,
    kernel: Array | None = None,
    tol_damping: float = float(DEFAULT_FIT["tol_damping"]),
    tol_added_mass: float = float(DEFAULT_FIT["tol_added_mass"]),
    passivity_tol: float = float(DEFAULT_FIT["passivity_tol"]),
    n_poles: int | None = None,
) -> FitDiagnostics:
    """The diagnostics of a realisation against the data.

    Relative errors are scaled per entry: the error of ``Bh_ij`` is divided by
    ``sqrt(sB_i sB_j)`` with ``sB_i = max_w |Bh_ii(w)|`` over the data, that of ``Ah_ij -
    Ah_inf_ij`` by ``sqrt(sA_i sA_j)`` with ``sA_i = max_w |Ah_ii - Ah_inf_ii|``
    (:meth:`RadiationData.scales`); the worst over entries and the data's frequencies is
    reported. ``R^2 = 1 - sum |Kr_fit - Kr|^2 / sum |Kr - mean(Kr)|^2`` over the entries of
    the kernel scaled the same way by ``sK_i = max_t |Kr_ii|``, with ``Kr`` the data's
    (:func:`retardation`, or ``kernel`` given at ``t``). Passivity: the smallest eigenvalue of
    ``S Bh_fit(w) S`` (``S = diag(sB)^-1/2``, symmetric part) on the data's frequencies and
    1200 log-spaced ones from a thousandth of the lowest to a thousand times the highest.
    """
    w = data.omega
    sb, sa = data.scales()
    fit = realisation.frequency_response(w)
    e_b = np.abs(_scaled(fit.real - data.Bh, sb))
    e_a = np.abs(_scaled(fit.imag / w[:, None, None] - (data.Ah - data.Ah_inf), sa))
    kb, ka = int(np.argmax(np.max(e_b, axis=(1, 2)))), int(np.argmax(np.max(e_a, axis=(1, 2))))
    tt = kernel_time_grid(data) if t is None else np.asarray(t, dtype=float)
    k_data = retardation(w, data.Bh, tt) if kernel is None else np.asarray(kernel)
    sk = _floor(np.max(np.abs(np.diagonal(k_data, axis1=1, axis2=2)), axis=0))
    kd, kf = _scaled(k_data, sk), _scaled(realisation.kernel(tt), sk)
    ss_tot = float(np.sum((kd - kd.mean(axis=0)) ** 2))
    r2 = 1.0 - float(np.sum((kf - kd) ** 2)) / ss_tot if ss_tot > 0 else math.nan
    poles = realisation.poles
    max_re = float(np.max(poles.real)) if poles.size else -math.inf
    margin, w_pass = _passivity(lambda om: realisation.frequency_response(om).real, w, sb)
    return FitDiagnostics(
        order=realisation.order,
        n_poles=int(poles.size if n_poles is None else n_poles),
        r2=r2,
        err_damping=float(np.max(e_b)),
        omega_err_damping=float(w[kb]),
        err_added_mass=float(np.max(e_a)),
        omega_err_added_mass=float(w[ka]),
        stable=bool(max_re < 0),
        max_pole_real=max_re,
        passive=bool(margin >= -passivity_tol),
        passivity_margin=margin,
        omega_passivity=w_pass,
        tol_damping=float(tol_damping),
        tol_added_mass=float(tol_added_mass),
        passivity_tol=float(passivity_tol),
    )


# --------------------------------------------------------------------------------------------
# Vector fitting
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Poles:
    """Poles of a real rational function: real ones and one of each complex pair (Im > 0)."""

    real: Array
    pairs: NDArray[np.complex128]

    @property
    def n(self) -> int:
        return self.real.size + 2 * self.pairs.size

    @classmethod
    def from_roots(cls, roots: NDArray[np.complex128], scale: float) -> _Poles:
        """Sort eigenvalues into real poles and pairs; reflect unstable ones (Re -> -|Re|);
        a pole on the imaginary axis moves to ``-1e-6 scale``."""
        roots = np.asarray(roots, complex)
        re = -np.abs(roots.real)
        re = np.where(re > -1e-9 * scale, -1e-6 * scale, re)
        roots = re + 1j * roots.imag
        tol = 1e-9 * scale
        real = np.sort(roots.real[np.abs(roots.imag) <= tol])
        pairs = roots[roots.imag > tol]
        return cls(real=real, pairs=pairs[np.argsort(pairs.imag)])

    def basis(self, s: NDArray[np.complex128]) -> NDArray[np.complex128]:
        """Columns ``1/(s - p)`` (real poles), then per pair ``1/(s-p) + 1/(s-p*)`` and
        ``i/(s-p) - i/(s-p*)``: real coefficients ``(c1, c2)`` give the residue ``c1 + i c2``."""
        s = s[:, None]
        cols = [1.0 / (s - self.real[None])]
        if self.pairs.size:
            a = 1.0 / (s - self.pairs[None])
            b = 1.0 / (s - np.conj(self.pairs)[None])
            cols += [np.stack([a + b, 1j * a - 1j * b], -1).reshape(s.shape[0], -1)]
        return np.concatenate(cols, axis=1)

    def state(self) -> tuple[Array, Array]:
        """``(A, b)`` of a real realisation of the basis: ``c (sI - A)^-1 b`` is the basis
        combination with coefficients ``coef`` for ``c = output_row(coef)``; a pair
        ``p = a' + i a''`` is the block ``[[a', -a''], [a'', a']]`` with input ``(1, 0)``."""
        n = self.n
        a = np.zeros((n, n))
        b = np.zeros(n)
        nr = self.real.size
        a[np.arange(nr), np.arange(nr)] = self.real
        b[:nr] = 1.0
        for k, p in enumerate(self.pairs):
            i = nr + 2 * k
            a[i : i + 2, i : i + 2] = [[p.real, -p.imag], [p.imag, p.real]]
            b[i] = 1.0
        return a, b

    def output_row(self, coef: Array) -> Array:
        """The row ``c`` of :meth:`state` for basis coefficients ``coef``: ``c1`` for a real
        pole, ``(2 c1, -2 c2)`` for a pair (the output ``2 Re(r z)`` of ``z' = p z + u``)."""
        out = np.array(coef, dtype=float)
        nr = self.real.size
        out[nr::2] *= 2.0
        out[nr + 1 :: 2] *= -2.0
        return out


def _initial_poles(n: int, w_lo: float, w_hi: float) -> _Poles:
    """``n`` starting poles: pairs ``-0.1 w +- i w`` log-spaced over the data, one real pole
    at the geometric mean when ``n`` is odd."""
    n_pairs = n // 2
    w = np.geomspace(w_lo, w_hi, n_pairs) if n_pairs > 1 else np.array([math.sqrt(w_lo * w_hi)])
    pairs = (-0.1 * w + 1j * w) if n_pairs else np.zeros(0, complex)
    real = np.array([-math.sqrt(w_lo * w_hi)]) if n % 2 else np.zeros(0)
    return _Poles(real=real, pairs=pairs[:n_pairs])


def _split_rows(m: NDArray[np.complex128], w_re: Array, w_im: Array) -> Array:
    """Real least-squares rows of complex rows ``m`` (K, ...): real parts weighted ``w_re``,
    imaginary parts ``w_im`` (each ``(K,)``)."""
    shape = (-1,) + (1,) * (m.ndim - 1)
    return np.concatenate([m.real * w_re.reshape(shape), m.imag * w_im.reshape(shape)], axis=0)


def _relocate(
    poles: _Poles, s: NDArray[np.complex128], f: NDArray[np.complex128],
    w_re: Array, w_im: Array,
) -> _Poles:  # fmt: skip
    """One pole relocation of relaxed vector fitting (Gustavsen 2006) for the columns of
    ``f`` (K, m) with common poles: solve ``sum r_n phi_n - f (d + sum c_n phi_n) = 0`` in
    least squares with ``Re sum_k (d + sum c_n phi_n(s_k)) = K``, then the new poles are the
    zeros of ``sigma = d + sum c_n phi_n``. Each column's own residues ``r`` are eliminated by
    a QR factorisation of its block (Deschrijver et al. 2008, "fast VF"), which leaves a small
    problem in ``(c, d)`` alone."""
    phi = poles.basis(s)  # (K, N)
    k, n = phi.shape
    m = f.shape[1]
    reduced = []
    for j in range(m):
        row = np.concatenate([phi, -f[:, j : j + 1] * phi, -f[:, j : j + 1]], axis=1)
        r = np.linalg.qr(_split_rows(row, w_re[:, j], w_im[:, j]), mode="r")
        reduced.append(r[n:, n:])  # the equations (c, d) must meet, r eliminated
    lhs = np.concatenate(reduced, axis=0)  # (m (N + 1), N + 1)
    relax = np.concatenate([np.sum(phi.real, axis=0), [float(k)]])
    weight = math.sqrt(float(np.sum(lhs * lhs))) / k
    lhs = np.vstack([lhs, weight * relax])
    rhs = np.zeros(lhs.shape[0])
    rhs[-1] = weight * k
    col = np.sqrt(np.sum(lhs * lhs, axis=0))
    col[col == 0] = 1.0
    x = np.linalg.lstsq(lhs / col, rhs, rcond=None)[0] / col
    c, d = x[:n], x[-1]
    if abs(d) < 1e-8:
        d = math.copysign(1e-8, d if d != 0 else 1.0)
    a, b = poles.state()
    zeros = np.linalg.eigvals(a - np.outer(b, poles.output_row(c)) / d)
    scale = float(np.max(np.abs(s.imag)))
    return _Poles.from_roots(zeros, scale)


def _residues(
    poles: _Poles, s: NDArray[np.complex128], f: NDArray[np.complex128],
    w_re: Array, w_im: Array,
) -> Array:  # fmt: skip
    """Basis coefficients ``(N, m)`` of each column of ``f`` with the poles fixed, by weighted
    least squares under ``sum_n c_n phi_n(0) = 0`` (``Kr^(0) = 0``)."""
    phi = poles.basis(s)
    phi0 = poles.basis(np.zeros(1, complex)).real  # (1, N)
    null = linalg.null_space(phi0)  # (N, N-1)
    out = np.zeros((phi.shape[1], f.shape[1]))
    if null.shape[1] == 0:
        return out
    for j in range(f.shape[1]):
        lhs = _split_rows(phi @ null, w_re[:, j], w_im[:, j])
        rhs = _split_rows(f[:, j], w_re[:, j], w_im[:, j])
        out[:, j] = null @ np.linalg.lstsq(lhs, rhs, rcond=None)[0]
    return out


def _ldp(e: Array, f: Array) -> Array | None:
    """Least distance programming: the shortest ``y`` with ``e y >= f`` by non-negative least
    squares (Lawson and Hanson 1974, ch. 23, with ``scipy.optimize.nnls``); None if
    infeasible."""
    m, n = e.shape
    mat = np.vstack([e.T, f[None, :]])  # (n + 1, m)
    rhs = np.zeros(n + 1)
    rhs[-1] = 1.0
    u, _ = optimize.nnls(mat, rhs, maxiter=50 * max(m, n + 1))
    r = mat @ u - rhs
    if abs(r[-1]) < 1e-12:
        return None
    return -r[:n] / r[-1]


def _lsi(lhs: Array, rhs: Array, g: Array, h: Array) -> Array | None:
    """``min ||lhs x - rhs||`` subject to ``g x >= h`` (least squares with inequality
    constraints, reduced to :func:`_ldp` through the QR factors of ``lhs``, which must have
    full column rank)."""
    q, r = np.linalg.qr(lhs)
    qr = q.T @ rhs
    rinv = linalg.solve_triangular(r, np.eye(r.shape[0]))
    y = _ldp(g @ rinv, h - g @ (rinv @ qr))
    return None if y is None else rinv @ (y + qr)


def _enforce_passivity(
    poles: _Poles, coef: Array, data: RadiationData, w_re: Array, w_im: Array, tol: float,
    rounds: int = 12,
) -> Array | None:  # fmt: skip
    """Residues changed as little as the fit's weighted error allows so that the fit's damping
    is positive semi-definite on the passivity grid (Gustavsen and Semlyen 2001: residue
    perturbation): at each local minimum of the scaled smallest eigenvalue below zero, with its
    eigenvector ``v``, the constraint ``v^T S Bh_fit S v >= 0`` is linear in the residues; the
    constrained least squares (:func:`_lsi`, ``Kr^(0) = 0`` kept) is solved again with every
    constraint met so far, until none is violated. None if it fails.

    Every grid frequency whose eigenvalue is below ``tol / 10`` gets a constraint, with the
    target ``tol / 10`` (a margin, so that the minimum between grid points stays above
    ``-tol``); done when every grid frequency is at ``-tol`` or above."""
    target = 0.0
    w = data.omega
    s = 1j * w
    sb, _ = data.scales()
    f = data.kernel_hat.reshape(w.size, 4)
    phi = poles.basis(s)
    null = linalg.null_space(poles.basis(np.zeros(1, complex)).real)
    nz = null.shape[1]
    blocks = [_split_rows(phi @ null, w_re[:, j], w_im[:, j]) for j in range(4)]
    lhs = linalg.block_diag(*blocks)
    rhs = np.concatenate([_split_rows(f[:, j], w_re[:, j], w_im[:, j]) for j in range(4)])
    grid = _passivity_grid(w)
    phi_grid = poles.basis(1j * grid).real @ null  # (G, nz): Bh_fit entry = phi_grid @ z_j
    scale = 1.0 / np.sqrt(np.outer(sb, sb)).ravel()
    z = np.linalg.lstsq(null, coef, rcond=None)[0]  # (nz, 4)
    rows: list[Array] = []
    for _ in range(rounds):
        b = (phi_grid @ z * scale).reshape(-1, 2, 2)
        lam, vec = np.linalg.eigh(0.5 * (b + np.swapaxes(b, 1, 2)))
        low = lam[:, 0]
        if np.all(low >= -tol):
            return null @ z
        bad = np.flatnonzero(low < target)
        for k in bad:
            v = vec[k, :, 0]
            weights = (np.outer(v, v).ravel() * scale)[:, None] * phi_grid[k][None, :]
            rows.append(weights.ravel())  # over z flattened entry-major
        g = np.vstack(rows)
        # z is (nz, 4) column-major in entries: flatten entry-major to match the block rows
        x = _lsi(lhs, rhs, g, np.full(g.shape[0], target))
        if x is None:
            return None
        z = x.reshape(4, nz).T
    return None


def _realise(poles: _Poles, coef: Array) -> Realisation:
    """A real realisation of ``sum_n R_n / (s - p_n)`` (residues from the basis coefficients
    ``coef`` (N, 4), entries ``(11, 12, 21, 22)``), each residue's rank as its states: a real
    pole ``p`` with ``R = U S V^T`` gives ``A = p I_r``, ``B = V^T``, ``C = U S``; a pair with
    ``R = U S V^H`` gives ``z' = p z + V^H u``, ``y = 2 Re(U S z)`` in real and imaginary
    parts."""
    blocks_a, blocks_b, blocks_c = [], [], []
    nr = poles.real.size
    for k, p in enumerate(poles.real):
        res = coef[k].reshape(2, 2)
        u, sv, vt = np.linalg.svd(res)
        r = int(np.sum(sv > 1e-12 * max(sv[0], 1e-300)))
        blocks_a.append(p * np.eye(r))
        blocks_b.append(vt[:r])
        blocks_c.append(u[:, :r] * sv[:r])
    for k, p in enumerate(poles.pairs):
        i = nr + 2 * k
        res = (coef[i] + 1j * coef[i + 1]).reshape(2, 2)
        u, sv, vh = np.linalg.svd(res)
        r = int(np.sum(sv > 1e-12 * max(sv[0], 1e-300)))
        eye = np.eye(r)
        blocks_a.append(np.block([[p.real * eye, -p.imag * eye], [p.imag * eye, p.real * eye]]))
        vb = vh[:r]
        blocks_b.append(np.vstack([vb.real, vb.imag]))
        cu = u[:, :r] * sv[:r]
        blocks_c.append(np.hstack([2.0 * cu.real, -2.0 * cu.imag]))
    if not blocks_a:
        return Realisation(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)))
    return Realisation(
        Ar=linalg.block_diag(*blocks_a), Br=np.vstack(blocks_b), Cr=np.hstack(blocks_c)
    )


def _vector_fit(
    data: RadiationData, n_poles: int, iterations: int
) -> tuple[_Poles, Array, Array, Array]:
    """Vector fitting of ``Kr^(i w)`` with ``n_poles`` common poles; residual weights make the
    real part's residual the scaled error of ``Bh`` and the imaginary part's (divided by
    ``w``) that of ``Ah - Ah_inf`` (:func:`fit_errors`)."""
    w = data.omega
    s = 1j * w
    sb, sa = data.scales()
    f = data.kernel_hat.reshape(w.size, 4)
    w_re = np.broadcast_to(1.0 / np.sqrt(np.outer(sb, sb)).ravel(), (w.size, 4))
    w_im = 1.0 / (w[:, None] * np.sqrt(np.outer(sa, sa)).ravel()[None])
    poles = _initial_poles(n_poles, float(w[0]), float(w[-1]))
    for _ in range(iterations):
        new = _relocate(poles, s, f, w_re, w_im)
        old = np.sort_complex(np.concatenate([poles.real, poles.pairs]))
        now = np.sort_complex(np.concatenate([new.real, new.pairs]))
        if old.size != now.size:  # a pair split into two real poles, or two merged
            poles = new
            continue
        moved = float(np.max(np.abs(now - old))) if old.size else 0.0
        poles = new
        if moved <= 1e-10 * float(w[-1]):
            break
    return poles, _residues(poles, s, f, w_re, w_im), w_re, w_im


def fit_state_space(
    data: RadiationData,
    *,
    tol_damping: float = float(DEFAULT_FIT["tol_damping"]),
    tol_added_mass: float = float(DEFAULT_FIT["tol_added_mass"]),
    max_order: int = int(DEFAULT_FIT["max_order"]),
    passivity_tol: float = float(DEFAULT_FIT["passivity_tol"]),
    iterations: int = int(DEFAULT_FIT["iterations"]),
) -> tuple[Realisation, FitDiagnostics]:
    """A stable, passive realisation ``(Ar, Br, Cr)`` of the data's retardation function, of
    the lowest order found that meets the tolerances.

    Fits ``Kr^(i w) = Bh(w) + i w (Ah(w) - Ah_inf)`` at the data's frequencies by vector
    fitting with ``N = 1, 2, ...`` common poles (module docstring), realises each fit, and
    returns the first whose worst relative errors of ``Bh`` and ``Ah - Ah_inf``
    (:func:`fit_errors`) are within ``tol_damping`` and ``tol_added_mass`` and which is
    passive within ``passivity_tol``; every fit is stable by construction. Defaults:
    :data:`DEFAULT_FIT` (2 % on each, up to 24 states).

    Parameters
    ----------
    data : the frequency data (validated by :meth:`RadiationData.validate` first, as
        :func:`radiation_model` does)
    tol_damping, tol_added_mass : the worst relative errors allowed [-]
    max_order : the largest number of states [-]
    passivity_tol : how far below zero the fit's scaled damping may fall at any frequency [-]
    iterations : pole relocations per number of poles (fewer when the poles settle)

    Returns
    -------
    (Realisation, FitDiagnostics)

    Raises
    ------
    RadiationFitError
        (key ``max_order``) when no number of poles up to ``max_order`` states meets them; the
        message gives the best fit found.
    """
    for key, value in (("tol_damping", tol_damping), ("tol_added_mass", tol_added_mass),
                       ("passivity_tol", passivity_tol)):  # fmt: skip
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise RadiationFitError(key, value, "must be a finite number > 0")
    for key, value in (("max_order", max_order), ("iterations", iterations)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
            raise RadiationFitError(key, value, "must be an integer >= 1")
    opts = dict(tol_damping=tol_damping, tol_added_mass=tol_added_mass,
                passivity_tol=passivity_tol)  # fmt: skip
    t = kernel_time_grid(data)
    k_data = retardation(data.omega, data.Bh, t)
    best: tuple[float, Realisation, FitDiagnostics] | None = None
    n = 2  # one pole cannot vanish at s = 0
    while True:
        poles, coef, w_re, w_im = _vector_fit(data, n, iterations)
        real = _realise(poles, coef)
        if real.order > max_order:
            break
        diag = fit_errors(data, real, t=t, kernel=k_data, n_poles=poles.n, **opts)
        if diag.meets_tolerances:
            return real, diag
        accurate = diag.err_damping <= tol_damping and diag.err_added_mass <= tol_added_mass
        if accurate and not diag.passive:
            fixed = _enforce_passivity(poles, coef, data, w_re, w_im, passivity_tol)
            if fixed is not None:
                real = _realise(poles, fixed)
                diag = fit_errors(data, real, t=t, kernel=k_data, n_poles=poles.n, **opts)
                if diag.meets_tolerances:
                    return real, diag
        score = max(diag.err_damping / tol_damping, diag.err_added_mass / tol_added_mass)
        score += 0.0 if diag.passive else 1.0
        if best is None or score < best[0]:
            best = (score, real, diag)
        n += 1
        if n > max_order:  # every pole adds a state at least
            break
    detail = ""
    if best is not None:
        d = best[2]
        detail = (
            f"; the best, order {d.order}, has err_damping={d.err_damping:.3g}, "
            f"err_added_mass={d.err_added_mass:.3g}, passive={d.passive}"
        )
    raise RadiationFitError(
        "max_order", max_order,
        f"{data.source}: no realisation up to {max_order} states meets tol_damping="
        f"{tol_damping:g}, tol_added_mass={tol_added_mass:g} and passivity{detail} (raise "
        "max_order or the tolerances, or check the data)",
    )  # fmt: skip


# --------------------------------------------------------------------------------------------
# The model
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class RadiationModel:
    """What a solver of the Cummins equation needs of a hull, and how it was obtained.

    Attributes
    ----------
    Ah_inf : added inertia at infinite frequency, ``(2, 2)`` [mass, mass*length;
        mass*length, mass*length^2]
    Mb : the body's own inertia, ``(2, 2)`` [as ``Ah_inf``]
    realisation : ``Kr(t) ~ Cr exp(Ar t) Br``
    diagnostics : the fit's, against ``data`` (None for a model given directly)
    data : the frequency data fitted (None for a model given directly)

    The solver takes ``M_inf = Mb + Ah_inf`` in place of the constant inertia, drops the
    hull's constant damping, and adds the states ``xr' = Ar xr + Br q'`` (``xr(0) = 0``) whose
    output ``Cr xr`` joins the left-hand side of the equations of motion.
    """

    Ah_inf: Array
    Mb: Array
    realisation: Realisation
    diagnostics: FitDiagnostics | None = None
    data: RadiationData | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        for key in ("Ah_inf", "Mb"):
            arr = np.array(getattr(self, key), dtype=float)
            if arr.shape != (2, 2) or not np.all(np.isfinite(arr)):
                raise ValueError(f"RadiationModel.{key} must be a finite 2x2 matrix")
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)

    @property
    def M_inf(self) -> Array:
        """``Mb + Ah_inf`` [as ``Ah_inf``]."""
        return self.Mb + self.Ah_inf

    @property
    def Ar(self) -> Array:
        """``Ar`` of the realisation [1/s]."""
        return self.realisation.Ar

    @property
    def Br(self) -> Array:
        """``Br`` of the realisation."""
        return self.realisation.Br

    @property
    def Cr(self) -> Array:
        """``Cr`` of the realisation."""
        return self.realisation.Cr

    @property
    def order(self) -> int:
        """States of the realisation."""
        return self.realisation.order

    def kernel(self, t: ArrayLike) -> Array:
        """The fit's ``Kr(t)`` [damping unit / s], ``(len(t), 2, 2)``."""
        return self.realisation.kernel(t)

    def kernel_frequency(self, omega: ArrayLike) -> NDArray[np.complex128]:
        """The fit's ``Kr^(w) = Bh(w) + i w (Ah(w) - Ah_inf)``, ``(len(omega), 2, 2)``."""
        return self.realisation.frequency_response(omega)

    def damping(self, omega: ArrayLike) -> Array:
        """The fit's ``Bh(w)`` [as the table's damping], ``(len(omega), 2, 2)``."""
        return self.kernel_frequency(omega).real

    def added_mass(self, omega: ArrayLike) -> Array:
        """The fit's ``Ah(w) = Ah_inf + Im Kr^(w) / w`` [as ``Ah_inf``], ``(len(omega), 2, 2)``
        (Ogilvie's relation in the frequency domain)."""
        om = np.atleast_1d(np.asarray(omega, dtype=float))
        return self.Ah_inf + self.kernel_frequency(om).imag / om[:, None, None]


def radiation_model(
    source: HullHydrodynamics | RadiationData,
    *,
    checks: Mapping[str, float] | None = None,
    **fit: Any,
) -> RadiationModel:
    """The radiation model of a hull: its data checked (:meth:`RadiationData.validate`), then
    fitted (:func:`fit_state_space`).

    Parameters
    ----------
    source : strip theory's coefficients over frequency (with ``omega = inf``), or data
        built from a table (:func:`radiation_data_from_table`)
    checks : overrides of :data:`DATA_CHECKS`
    **fit : overrides of :data:`DEFAULT_FIT`

    Raises
    ------
    RadiationDataError, RadiationFitError
        (both ``ValueError``) naming the column or setting.
    """
    data = source if isinstance(source, RadiationData) else radiation_data(source)
    data.validate(**dict(checks or {}))
    real, diag = fit_state_space(data, **fit)
    return RadiationModel(
        Ah_inf=data.Ah_inf, Mb=data.Mb, realisation=real, diagnostics=diag, data=data
    )
