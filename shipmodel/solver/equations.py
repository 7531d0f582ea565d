"""The equations of a batch of cases, elementwise over the cases (loads on the last axis):
the mode of a piece, the loads' kinematics, the coefficients and their polynomials in time,
the accelerations, the derivatives at the samples, the contact forces, the rate bound, the
particular solution of a constant piece (docs/model.md, "Several loads" and "The state and
its blocks"). With ``Lt_i = Lg - u_i``::

    M = M0 + sum_i m_i [[1, Lt_i], [Lt_i, Lt_i^2]]              (masses on the deck)
    Cd = Cd0 + sum_i [[0, -2 m_i u_i'], [0, -2 m_i u_i' Lt_i]]
    F = sum_i m_i g0 [1, Lt_i] + [0, m_i h_i u_i'']            (the last for driven loads)
    P_i = m_i [g0 - z'' + 2 u_i' theta' - theta'' Lt_i]        (eq. 17 with v0 -> u_i')

and, with eq. (16)'s term, ``+ h_i theta theta''`` in ``P_i``. The blocks of
:mod:`shipmodel.solver.blocks` add their terms after the hull's and the loads', so that a case
without blocks has the arithmetic of the paper's model. Sums over the loads run in a fixed
order, so a case's numbers never depend on the cases or the padding beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..loads import stop_times
from ..model import stiffness_entries, undamped_frequencies
from .arith import damping_norm, solve2
from .blocks import TERM_NAMES, Terms, poly_at

Array = NDArray[np.float64]

#: Per-load status codes: on the deck (unless it departed), and off it after an event (a loss
#: of contact). A block may define more (airborne, not landed) for its loads.
ON_DECK, LEFT = 0, 1
_BINOM = [[1], [1, 1], [1, 2, 1], [1, 3, 3, 1]]


def lsum(x: Array) -> Array:
    """Sum over the loads (last axis) in a fixed order: absent loads add exact zeros, so a
    case's sums do not depend on how many loads the batch is padded to."""
    if x.shape[-1] == 1:
        return x[..., 0].copy()
    total = x[..., 0] + x[..., 1]
    for j in range(2, x.shape[-1]):
        total += x[..., j]
    return total


@dataclass
class Mode:
    """What holds for one piece of each case: which loads are ``on`` the deck, which ``run``
    (move with their acceleration), and the frozen time of motion ``t_frozen`` [s] of the
    others (0 before the start, the stop time once parked); each ``(N, n_loads)``; and the
    loads' ``status`` codes (:data:`ON_DECK`, :data:`LEFT` or a block's own: a block's load in
    the air or not landed yet), or None where no block asks (the bare hull)."""

    on: NDArray[np.bool_]
    run: NDArray[np.bool_]
    t_frozen: Array
    status: NDArray[np.int8] | None = None

    def take(self, idx: ArrayLike) -> Mode:
        parts = (self.on, self.run, self.t_frozen, self.status)
        return Mode(*(None if x is None else np.take(x, idx, axis=0) for x in parts))


def take(x, idx: NDArray[np.int64]):
    """``x.take(idx)`` of cases or a :class:`Mode`, or ``x`` itself when ``idx`` is every row
    in order (a round's groups often hold every case; nothing writes into them)."""
    n = len(x.on) if isinstance(x, Mode) else len(x)
    if idx.shape == (n,) and (n == 0 or bool((np.diff(idx) == 1).all()) and idx[0] == 0):
        return x
    return x.take(idx)


def mode_at(lc, t: Array, leave: Array, status: NDArray[np.int8]) -> Mode:
    """The mode of the piece that contains ``t`` (its midpoint) [s]."""
    since = t[:, None] - lc.t_start
    stop = stop_times(lc.v0, lc.acc)
    still = (lc.v0 == 0) & (lc.acc == 0)
    run = (since >= 0) & (since < stop) & ~still
    frozen = np.where(since < 0, 0.0, np.minimum(np.maximum(since, 0.0), stop))
    on = lc.present & (status == ON_DECK) & (t[:, None] < leave)
    return Mode(on, run, np.where(run, 0.0, np.where(still, 0.0, frozen)), status)


def kinematics(lc, mode: Mode, t: Array):
    """``u, u', u''`` of every load [ft, ft/s, ft/s^2] at ``t`` (broadcast ``(..., N, 1)``):
    a polynomial in ``t`` inside a piece, as the mode fixes the branch of each load."""
    tr = np.where(mode.run, t - lc.t_start, mode.t_frozen)
    u = lc.x0 + lc.v0 * tr + 0.5 * lc.acc * tr * tr
    ud = np.where(mode.run, lc.v0 + lc.acc * tr, 0.0)
    udd = np.where(mode.run, lc.acc, 0.0)
    return u, ud, udd


def sums(lc, mode: Mode, u: Array, ud: Array, udd: Array):
    """The matrices' entries with the loads on the deck: ``M`` (11, 12, 21, 22), the loaded
    entries ``Cd12, Cd22`` of ``Cd``, and ``F`` (1, 2), each ``(..., N)``."""
    lt = lc.Lg[:, None] - u
    mm = np.where(mode.on & lc.is_mass, lc.m, 0.0)  # masses in contact
    mw = np.where(mode.on, lc.m, 0.0)  # weights in contact (masses and forces)
    s1 = lsum(mm * lt)
    M = (lc.a + lsum(mm), -lc.d + s1, -lc.D + s1, lc.A + lsum(mm * lt * lt))
    c12 = -lc.e - 2.0 * lsum(mm * ud)
    c22 = lc.B - 2.0 * lsum(mm * ud * lt)
    moment = lsum(np.where(mode.on & lc.driven, lc.m * lc.h * udd, 0.0))
    F = (lc.g0 * lsum(mw), lc.g0 * lsum(mw * lt) + moment)
    return M, (c12, c22), F, lt, mm


def coefficients(lc, mode: Mode, t: Array, theta_term: bool) -> list[Array]:
    """The coefficients at the times ``t`` [s] (any shape ending in the case axis): ``M``
    (11, 12, 21, 22), ``Cd12``, ``Cd22``, ``F`` (1, 2) and, with ``theta_term``, the sums
    ``m_i h_i`` and ``m_i h_i Lt_i`` of eq. (16)'s term; each broadcast to ``t``."""
    u, ud, udd = kinematics(lc, mode, t[..., None])
    M, (c12, c22), F, lt, mm = sums(lc, mode, u, ud, udd)
    out = [*M, c12, c22, *F]
    if theta_term:
        out += [lsum(mm * lc.h), lsum(mm * lc.h * lt)]
    return [np.broadcast_to(x, t.shape) for x in out]


def coefficient_polynomials(lc, mode: Mode, t0: Array) -> list[list[Array]]:
    """The coefficients of :func:`coefficients` (``theta_term`` off) inside a piece as
    polynomials in ``s = t - t0`` [s], each a list of per-case coefficients ``(N,)`` of
    ``s^0, s^1, ...``: every ``u_i`` is a quadratic in the time, so ``M12 = M21`` and ``F2``
    are quadratics, ``M22`` a quartic, ``Cd12`` linear and ``Cd22`` a cubic."""
    u, u1, u2 = kinematics(lc, mode, t0[:, None])
    p1, p2 = u1, np.where(mode.run, 0.5 * lc.acc, 0.0)  # u = u + p1 s + p2 s^2
    l0, l1, l2 = lc.Lg[:, None] - u, -p1, -p2  # Lt = Lg - u
    mm = np.where(mode.on & lc.is_mass, lc.m, 0.0)
    mw = np.where(mode.on, lc.m, 0.0)
    s1 = [lsum(mm * x) for x in (l0, l1, l2)]
    s2 = [
        lsum(mm * x)
        for x in (l0 * l0, 2.0 * l0 * l1, l1 * l1 + 2.0 * l0 * l2, 2.0 * l1 * l2, l2 * l2)
    ]
    ul = [  # u' Lt = (p1 + 2 p2 s)(l0 + l1 s + l2 s^2)
        lsum(mm * x)
        for x in (p1 * l0, p1 * l1 + 2.0 * p2 * l0, p1 * l2 + 2.0 * p2 * l1, 2.0 * p2 * l2)
    ]
    moment = lsum(np.where(mode.on & lc.driven, lc.m * lc.h * u2, 0.0))
    return [
        _trim(p)
        for p in [
            [lc.a + lsum(mm)],
            [-lc.d + s1[0], s1[1], s1[2]],
            [-lc.D + s1[0], s1[1], s1[2]],
            [lc.A + s2[0], *s2[1:]],
            [-lc.e - 2.0 * lsum(mm * p1), -4.0 * lsum(mm * p2)],
            [lc.B - 2.0 * ul[0], *(-2.0 * x for x in ul[1:])],
            [lc.g0 * lsum(mw)],
            [lc.g0 * lsum(mw * l0) + moment, lc.g0 * lsum(mw * l1), lc.g0 * lsum(mw * l2)],
        ]
    ]


def _trim(p: list[Array]) -> list[Array]:
    """A polynomial without its highest coefficients that are zero for every case (loads at
    constant speed: ``u`` linear): Horner's rule then skips only exact zeros, so its values
    are the same."""
    while len(p) > 1 and not p[-1].any():
        p = p[:-1]
    return p


def _rows(a: Array | None, r: int, v) -> Array | None:
    """Row ``r`` of a matrix ``a (rows, cols, ...)`` times the vector ``v`` (a sequence of
    arrays), summed over the columns in order; None when ``a`` is None."""
    if a is None:
        return None
    if not a.shape[1]:  # a block without states of its own
        return 0.0
    total = a[r, 0] * v[0]
    for c in range(1, a.shape[1]):
        total = total + a[r, c] * v[c]
    return total


def block_rhs(terms: Terms, s: Array, q: tuple, qd: tuple, x: Array):
    """The blocks' side of the equations at ``s = t - t0`` [s]: the forces they add to the
    right-hand side of the q-equations, ``dF - dK q - dCd q' - Cx x`` (a pair), and ``x'``."""
    at = terms.at(s)
    out = []
    for r in range(2):
        f = -_rows(at["Cx"], r, x)
        for name, v in (("dK", q), ("dCd", qd)):
            if at[name] is not None:
                f = f - _rows(at[name], r, v)
        out.append(f if at["dF"] is None else f + at["dF"][r])
    xd = [
        _rows(at["Ax"], j, x) + _rows(at["Xq"], j, q) + _rows(at["Xv"], j, qd) + at["fx"][j]
        for j in range(x.shape[0])
    ]
    return out, np.stack(xd) if xd else np.zeros((0, *np.shape(s)))


def accel_from(lc, cf: list[Array], y: Array, theta_term: bool, extra=None):
    """``z'', theta''`` [ft/s^2, rad/s^2] from the coefficients ``cf`` of
    :func:`coefficients` and the state ``y = [z, theta, z', theta', x]``; with ``extra``
    (:func:`block_rhs`'s returns at the same times), its forces and ``x'`` as a third."""
    z, th, zd, thd = y[0], y[1], y[2], y[3]
    m11, m12, m21, m22, c12, c22, f1, f2 = cf[:8]
    if theta_term:  # eq. (16): + h theta theta'' in P_i moves -m_i h_i theta to the theta'' column
        m12 = m12 - cf[8] * th
        m22 = m22 - cf[9] * th
    r1 = f1 - lc.b * zd - c12 * thd - lc.c * z + lc.g * th
    r2 = f2 + lc.E * zd - c22 * thd + lc.G * z - lc.C * th
    if extra is None:
        return solve2(m11, m12, m21, m22, r1, r2)
    (b1, b2), xd = extra
    return (*solve2(m11, m12, m21, m22, r1 + b1, r2 + b2), xd)


def accel(lc, mode: Mode, t: Array, y: Array, theta_term: bool, terms=None, t0=None):
    """``z'', theta''`` [ft/s^2, rad/s^2] at ``t`` [s] and state ``y`` (each ``(..., N)``),
    and the kinematics ``(u, u', Lt)`` reused for ``P_i``; with blocks (``terms`` of the
    pieces that start at ``t0``) ``x'`` before the kinematics."""
    u, ud, udd = kinematics(lc, mode, t[..., None])
    M, (c12, c22), F, lt, mm = sums(lc, mode, u, ud, udd)
    cf = [*M, c12, c22, *F]
    if theta_term:
        cf += [lsum(mm * lc.h), lsum(mm * lc.h * lt)]
    extra = None
    if terms is not None:
        extra = block_rhs(terms, t - t0, (y[0], y[1]), (y[2], y[3]), y[4:])
    return (*accel_from(lc, cf, y, theta_term, extra), (u, ud, lt))


def contact_forces(lc, mode: Mode, y, zdd, thdd, kin, theta_term: bool) -> Array:
    """``P_i`` [lbf] of every load, ``(..., N, n_loads)``: eq. (17) with ``v0 -> u_i'`` for
    a mass, ``m g0`` for a force, 0 off the deck."""
    _, ud, lt = kin
    p = lc.m * (lc.g0[:, None] - zdd[..., None] + 2.0 * ud * y[3][..., None] - thdd[..., None] * lt)
    if theta_term:
        p = p + lc.m * lc.h * (y[1] * thdd)[..., None]
    p = np.where(lc.is_mass, p, lc.m * lc.g0[:, None])
    p = np.where(mode.on, p, 0.0)
    for b in lc.blocks:  # the blocks' share of the contact forces
        q = [(y[0], y[1]), (y[2], y[3]), (zdd, thdd)]
        p = b.contact(lc, mode, q, [y[4:]], kin, [p])[0]
    return p


def _dot(a, x, b, y):  # a x + b y, a term left out where its coefficient is None
    if a is None:
        return None if b is None else b * y
    return a * x if b is None else a * x + b * y


def _mv(m, v):
    return _dot(m[0], v[0], m[1], v[1]), _dot(m[2], v[0], m[3], v[1])


def _sub(r, w, x):  # r - w x (r None: zero)
    if x is None:
        return r
    x = x if w == 1 else w * x
    return -x if r is None else r - x


def _matrix_derivatives(lc, mode: Mode, t: Array):
    """``M`` at ``t`` and the derivatives of ``M``, ``Cd``, ``F`` (orders 0 to 3, None for the
    entries that are zero), with the kinematics ``(u', u'', Lt)`` of every load."""
    u, u1, u2 = kinematics(lc, mode, t[..., None])
    lt = lc.Lg[:, None] - u
    mm = np.where(mode.on & lc.is_mass, lc.m, 0.0)
    mw = np.where(mode.on, lc.m, 0.0)
    s_u1, s_u2 = lsum(mm * u1), lsum(mm * u2)
    s1 = lsum(mm * lt)
    M0 = (lc.a + lsum(mm), -lc.d + s1, -lc.D + s1, lc.A + lsum(mm * lt * lt))
    c12, c22 = -lc.e - 2.0 * s_u1, lc.B - 2.0 * lsum(mm * u1 * lt)
    moment = lsum(np.where(mode.on & lc.driven, lc.m * lc.h * u2, 0.0))
    F0 = (lc.g0 * lsum(mw), lc.g0 * lsum(mw * lt) + moment)
    s_6 = lsum(6.0 * mm * u1 * u2)  # in the third derivative of M22 and the second of Cd22
    # d/dt Lt = -u', u''' = 0: (Lt^2)' = -2 Lt u', (Lt^2)'' = 2 u'^2 - 2 Lt u'',
    # (Lt^2)''' = 6 u' u''; (u' Lt)' = u'' Lt - u'^2, (u' Lt)'' = -3 u' u'', (u' Lt)''' = -3 u''^2
    dM = [
        None,
        (None, -s_u1, -s_u1, lsum(-2.0 * mm * lt * u1)),
        (None, -s_u2, -s_u2, lsum(mm * (2.0 * u1 * u1 - 2.0 * lt * u2))),
        (None, None, None, s_6),
    ]
    Cd = [
        (lc.b, c12, -lc.E, c22),
        (None, -2.0 * s_u2, None, lsum(-2.0 * mm * (u2 * lt - u1 * u1))),
        (None, None, None, s_6),
        (None, None, None, lsum(6.0 * mm * u2 * u2)),
    ]
    F = [F0, (None, -lc.g0 * lsum(mw * u1)), (None, -lc.g0 * lsum(mw * u2)), (None, None)]
    return M0, dM, Cd, F, (u1, u2, lt)


def derivatives(lc, mode: Mode, t: Array, y: Array, terms: Terms | None = None, t0=None):
    """``q, q', ..., q^(5)`` (pairs ``(z, theta)``) at ``t`` [s] and state ``y (d, R)`` from
    the equations (``theta_term`` off, so that they are linear in the state), the kinematics
    ``(u', u'', Lt)`` of every load ``(R, n_loads)`` and, with blocks (``terms`` of the
    pieces that start at ``t0``), ``x, x', ..., x^(4)`` (each ``(nx, R)``; else None). ``t``
    may also be ``(S, R)`` (samples of a piece) with ``y (d, S, R)``.

    Inside a piece ``M``, ``Cd``, ``F`` and the blocks' terms are polynomials in ``t``, so
    ``k`` derivatives of the equations give (Leibniz)
    ``M q^(2+k) = F^(k) - K q^(k) - sum_j C(k,j) [Cd^(j) q^(1+k-j) + M^(j) q^(2+k-j)]`` (the
    last for ``j >= 1``) and
    ``x^(k+1) = sum_j C(k,j) [Ax^(j) x^(k-j) + Xq^(j) q^(k-j) + Xv^(j) q^(1+k-j)] + fx^(k)``.
    """
    M0, dM, Cd, F, kin = _matrix_derivatives(lc, mode, t)
    K = stiffness_entries(lc)
    q = [(y[0], y[1]), (y[2], y[3])]
    xs = None if terms is None else [y[4:]]
    tb = None if terms is None else _term_derivatives(terms, t - t0)
    for k in range(4):
        kq = _mv(K, q[k])
        r1, r2 = _sub(F[k][0], 1, kq[0]), _sub(F[k][1], 1, kq[1])
        for j in range(k + 1):
            cq = _mv(Cd[j], q[1 + k - j])
            r1, r2 = _sub(r1, _BINOM[k][j], cq[0]), _sub(r2, _BINOM[k][j], cq[1])
            if j >= 1:
                mq = _mv(dM[j], q[2 + k - j])
                r1, r2 = _sub(r1, _BINOM[k][j], mq[0]), _sub(r2, _BINOM[k][j], mq[1])
        if tb is not None:
            r1, r2 = _block_leibniz(tb, k, q, xs, r1, r2)
        q.append(solve2(*M0, r1, r2))
        if tb is not None:
            xs.append(_state_leibniz(tb, k, q, xs))
    return q, kin, xs


def _term_derivatives(terms: Terms, s: Array) -> list[dict]:
    """The blocks' terms and their first three derivatives at ``s``, by name: None where a
    derivative vanishes (its order at least the term's number of powers), a term constant in
    its piece as a broadcast view of its coefficients (the values :func:`poly_at` gives)."""
    out = []
    for j in range(4):
        at = {}
        for name, a in zip(TERM_NAMES, terms._all(), strict=True):
            if a is None or j >= a.shape[0]:
                at[name] = None
            elif a.shape[0] == 1:
                at[name] = a[0].reshape(a.shape[1:-1] + (1,) * (np.ndim(s) - 1) + a.shape[-1:])
            else:
                at[name] = poly_at(a, s, j)
        if at["Ax"] is not None and terms.Ax.shape[0] == 1:
            at["Ax"] = _diagonals(at["Ax"])
        out.append(at)
    return out


class _Diagonals(tuple):
    """A constant square term by its nonzero diagonals: ``(offset, (nx, ...))`` pairs by
    offset (a radiation realisation's 1 x 1 and 2 x 2 blocks: three of them)."""


def _diagonals(a: Array) -> _Diagonals:
    """The nonzero diagonals of ``a (nx, nx, ...)`` (entry ``r`` of offset ``o``: ``a[r, r +
    o]``, zero where ``r + o`` is outside), by offset."""
    nx = a.shape[0]
    r = np.arange(nx)
    out = []
    for o in range(-(nx - 1), nx):
        ok = (r + o >= 0) & (r + o < nx)
        dg = np.zeros((nx, *a.shape[2:]))
        dg[ok] = a[r[ok], r[ok] + o]
        if dg.any():
            out.append((o, dg))
    return _Diagonals(out)


def _diag_mat(a: _Diagonals, v) -> Array:
    """:func:`_mat` of a term given by its diagonals: each row's products added in the order
    of the columns (the diagonals' offsets), as :func:`_mat` adds them with exact zeros
    between them: the same sums, with the products of the nonzero diagonals alone."""
    nx = v.shape[0]
    total = np.zeros(np.broadcast_shapes(a[0][1].shape if a else (nx,), v.shape))
    for o, dg in a:
        lo, hi = max(0, -o), min(nx, nx - o)
        total[lo:hi] += dg[lo:hi] * v[lo + o : hi + o]
    return total


def _mat(a: Array | None, v) -> Array | None:
    """Every row of ``a (rows, cols, ...)`` times the vector ``v``, summed over the columns in
    order (:func:`_rows` for all the rows at once, the same sums); None when ``a`` is None;
    ``a`` given by its diagonals (:class:`_Diagonals`): :func:`_diag_mat`."""
    if isinstance(a, _Diagonals):
        return _diag_mat(a, v) if a else None
    if a is None or not a.shape[1]:  # none, or a block without states of its own
        return None
    total = a[:, 0] * v[0]
    for c in range(1, a.shape[1]):
        total = total + a[:, c] * v[c]
    return total


def _plus(x, y):
    """``x + y``, a None term left out."""
    if x is None:
        return y
    return x if y is None else x + y


def _block_leibniz(tb: list[dict], k: int, q: list, xs: list, r1, r2):
    """The blocks' terms of the ``k``-th derivative of the q-equations added to ``r``:
    ``dF^(k) - sum_j C(k,j) [Cx^(j) x^(k-j) + dK^(j) q^(k-j) + dCd^(j) q^(1+k-j)]`` (a
    vanishing derivative's terms left out: they add exact zeros)."""
    out = [r1, r2]
    for j in range(k + 1):
        d = tb[j]
        f = _mat(d["Cx"], xs[k - j])
        f = _plus(f, _mat(d["dK"], q[k - j]))
        f = _plus(f, _mat(d["dCd"], q[1 + k - j]))
        if f is not None:
            for r in range(2):
                out[r] = out[r] - _BINOM[k][j] * f[r]
    if tb[k]["dF"] is not None:
        for r in range(2):
            out[r] = out[r] + tb[k]["dF"][r]
    return out[0], out[1]


def _state_leibniz(tb: list[dict], k: int, q: list, xs: list) -> Array:
    """``x^(k+1)`` from the derivatives up to ``q^(k+1)``, ``x^(k)``, every row at once (a
    vanishing derivative's terms left out)."""
    if not xs[0].shape[0]:
        return xs[0]
    total = None
    for j in range(k + 1):
        d = tb[j]
        term = _plus(_plus(_mat(d["Ax"], xs[k - j]), _mat(d["Xq"], q[k - j])),
                     _mat(d["Xv"], q[1 + k - j]))  # fmt: skip
        if term is not None:
            term = _BINOM[k][j] * term
            total = term if total is None else total + term
    total = _plus(total, tb[k]["fx"])
    if total is None:
        return np.zeros_like(xs[0])
    return np.broadcast_to(total, xs[0].shape).copy()


def force_derivatives(lc, mode: Mode, q, kin, xs=None) -> list[Array]:
    """``P_i`` [lbf] and its first three time derivatives for every load, each
    ``(R, n_loads)``, from ``q^(k)`` of :func:`derivatives`: eq. (17) with ``v0 -> u_i'``
    differentiated with ``u_i''' = 0``; ``m g0`` (and zeros) for a force; zeros off the deck."""
    u1, u2, lt = kin
    z = [c[0][..., None] for c in q]
    th = [c[1][..., None] for c in q]
    # P_0 = g0 - z'' + 2 u' theta' - theta'' Lt and its derivatives, each in place in the
    # order of its terms (a + b is b + a, and m p is p m, exactly)
    terms = [
        (lc.g0[:, None] - z[2], [(2.0, u1, th[1])], th[2]),
        (-z[3], [(2.0, u2, th[1]), (3.0, u1, th[2])], th[3]),
        (-z[4], [(5.0, u2, th[2]), (4.0, u1, th[3])], th[4]),
        (-z[5], [(9.0, u2, th[3]), (5.0, u1, th[4])], th[5]),
    ]
    mass = mode.on & lc.is_mass
    every = bool(mass.all())
    shape = np.broadcast_shapes(u1.shape, u2.shape, lt.shape, th[0].shape)
    tmp = np.empty(shape)
    out = []
    for head, products, tail in terms:
        (c, u, x), *more = products
        p = np.multiply(c, u, out=np.empty(shape))
        p *= x
        p += head
        for c, u, x in more:
            np.multiply(c, u, out=tmp)
            tmp *= x
            p += tmp
        np.multiply(tail, lt, out=tmp)
        p -= tmp
        if every:  # a mass on the deck for every entry: m p itself
            p *= lc.m
            out.append(p)
        else:
            out.append(np.where(mass, lc.m * p, 0.0))
    forces = mode.on & ~lc.is_mass
    if forces.any():
        out[0] = np.where(forces, lc.m * lc.g0[:, None], out[0])
    for b in lc.blocks:  # the blocks' share of the contact forces
        out = b.contact(lc, mode, q, xs, kin, out)
    return out


def rate(lc, mode: Mode, t: Array) -> Array:
    """The largest rate of the first-order system [1/s] at ``t`` (``(N,)`` or ``(S, N)``):
    the higher undamped frequency plus the scaled norm of ``M^-1 Cd``, and the fastest rate
    of any block's states."""
    u, ud, udd = kinematics(lc, mode, t[..., None])
    M, (c12, c22), _, _, _ = sums(lc, mode, u, ud, udd)
    _, w_hi = undamped_frequencies(M, stiffness_entries(lc))
    v11, v21 = solve2(*M, lc.b, -lc.E)  # M^-1 Cd, column by column
    v12, v22 = solve2(*M, c12, c22)
    rho = w_hi + damping_norm(lc, (v11, v12, v21, v22))
    for b in lc.blocks:
        rho = np.maximum(rho, b.rate(lc, mode, t))
    return rho


def first_order(lc, mode: Mode, t0: Array, terms: Terms | None = None):
    """The particular solution ``y_p = p0 + p1 s + p2 s^2`` (``s = t - t0`` [s], each
    ``(d, N)``) of a piece with constant coefficients and forces moving (``F`` quadratic in
    ``s``), and its first-order matrix ``A (d, d, N)`` [1/s, 1/s^2].

    Without blocks, in second-order form: ``q_p = alpha + beta s + gamma s^2`` with
    ``K gamma = F2``, ``K beta = F1 - 2 Cd gamma``, ``K alpha = F0 - Cd beta - 2 M gamma``;
    with blocks, ``A p2 = -b2``, ``A p1 = 2 p2 - b1``, ``A p0 = p1 - b0`` for the forcing
    ``b0 + b1 s + b2 s^2`` of ``y' = A y + b``."""
    nb = len(lc)
    u, u1, u2 = kinematics(lc, mode, t0[:, None])
    M, (c12, c22), F, _, _ = sums(lc, mode, u, u1, u2)
    mw = np.where(mode.on, lc.m, 0.0)
    Cd = (lc.b, c12, -lc.E, c22)
    K = stiffness_entries(lc)
    zero = np.zeros(nb)
    f1 = (zero, -lc.g0 * lsum(mw * u1))
    f2 = (zero, -0.5 * lc.g0 * lsum(mw * u2))
    w = [solve2(*M, -K[0], -K[2]), solve2(*M, -K[1], -K[3])]  # columns of -M^-1 K
    v = [solve2(*M, -Cd[0], -Cd[2]), solve2(*M, -Cd[1], -Cd[3])]  # of -M^-1 Cd
    d = 4 + (0 if terms is None else terms.Ax.shape[1])
    a = np.zeros((d, d, nb))
    a[0, 2] = a[1, 3] = 1.0
    for j in range(2):
        a[2, j], a[3, j] = w[j]
        a[2, 2 + j], a[3, 2 + j] = v[j]
    if terms is not None:
        return _first_order_blocks(lc, M, (F, f1, f2), a, terms)
    gamma = solve2(*K, *f2)
    cg = _mv(Cd, gamma)
    beta = solve2(*K, f1[0] - 2.0 * cg[0], f1[1] - 2.0 * cg[1])
    cb, mg = _mv(Cd, beta), _mv(M, gamma)
    alpha = solve2(*K, F[0] - cb[0] - 2.0 * mg[0], F[1] - cb[1] - 2.0 * mg[1])
    p0 = np.stack([alpha[0], alpha[1], beta[0], beta[1]])
    p1 = np.stack([beta[0], beta[1], 2.0 * gamma[0], 2.0 * gamma[1]])
    p2 = np.stack([gamma[0], gamma[1], zero, zero])
    return (p0, p1, p2), a


def _first_order_blocks(lc, M, forces, a: Array, terms: Terms):
    """:func:`first_order` with blocks (their terms constant in the piece): the block rows
    and columns of ``A``, and the particular solution of the first-order system."""
    nx, nb = terms.Ax.shape[1], a.shape[2]
    at = {k: None if x is None else x[0] for k, x in zip(TERM_NAMES, terms._all(), strict=True)}
    for c in range(2):  # -M^-1 (dK, dCd, Cx) in the acceleration rows
        for name, cols in (("dK", range(0, 2)), ("dCd", range(2, 4))):
            if at[name] is not None:
                col = solve2(*M, -at[name][0, c], -at[name][1, c])
                a[2, cols[c]] += col[0]
                a[3, cols[c]] += col[1]
    for j in range(nx):
        a[2, 4 + j], a[3, 4 + j] = solve2(*M, -at["Cx"][0, j], -at["Cx"][1, j])
    a[4:, 0:2], a[4:, 2:4], a[4:, 4:] = at["Xq"], at["Xv"], at["Ax"]
    b = np.zeros((3, 4 + nx, nb))  # the forcing b0 + b1 s + b2 s^2 of y' = A y + b
    for k, f in enumerate(forces):
        if terms.dF is not None and k < terms.dF.shape[0]:
            f = (f[0] + terms.dF[k, 0], f[1] + terms.dF[k, 1])
        b[k, 2], b[k, 3] = solve2(*M, *f)
        if k < terms.fx.shape[0]:
            b[k, 4:] = terms.fx[k]
    mat = np.moveaxis(a, -1, 0)

    def solve(rhs):
        return np.linalg.solve(mat, rhs.T[..., None])[..., 0].T

    p2 = solve(-b[2])
    p1 = solve(2.0 * p2 - b[1])
    p0 = solve(p1 - b[0])
    return (p0, p1, p2), a


def static_state(lc) -> Array:
    """The initial state ``(d, N)``: the static equilibrium with every load at its start,
    ``K q_st = sum_i m_i g0 [1, Lg - x0_i]`` plus the blocks' static loads, ``q' = 0``, and
    the blocks' initial states."""
    pres = np.where(lc.present, lc.m, 0.0)
    f1, f2 = lc.g0 * lsum(pres), lc.g0 * lsum(pres * (lc.Lg[:, None] - lc.x0))
    for b in lc.blocks:
        extra = b.static_load(lc)
        if extra is not None:
            f1, f2 = f1 + extra[0], f2 + extra[1]
    z_st, th_st = solve2(*stiffness_entries(lc), f1, f2)
    y = np.zeros((4 + lc.n_extra, len(lc)))
    y[0], y[1] = z_st, th_st
    lo = 4
    for b in lc.blocks:
        y[lo : lo + b.size] = b.initial(lc, y[:2])
        lo += b.size
    return y


def static_scale(lc, y_st: Array) -> Array:
    """The scales ``(z_st, theta_st)`` ``(2, N)`` of the normalised results: the initial
    static state ``y_st``'s, or the equilibrium under a block's
    :meth:`shipmodel.solver.blocks.StateBlock.scale_load` (the first that gives one)."""
    for b in lc.blocks:
        f = b.scale_load(lc)
        if f is not None:
            return np.stack(solve2(*stiffness_entries(lc), f[0], f[1]))
    return y_st[:2]


def quasi_static(lc, on_qs: NDArray[np.bool_], kin, zero: Array) -> list:
    """``K^-1 F`` [ft, rad] and its first three time derivatives with the loads ``on_qs``
    on the deck at their places (``kin`` of :func:`derivatives`)."""
    u1, u2, lt = kin
    w = np.where(on_qs, lc.m, 0.0)
    moment = lsum(np.where(on_qs & lc.driven, lc.m * lc.h * u2, 0.0))
    F = (lc.g0 * lsum(w), lc.g0 * lsum(w * lt) + moment)
    dF = [F, (zero, -lc.g0 * lsum(w * u1)), (zero, -lc.g0 * lsum(w * u2))]
    K = stiffness_entries(lc)
    return [solve2(*K, *f) for f in dF] + [(zero, zero)]
