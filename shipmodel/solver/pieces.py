"""Piece planning: the run of each case cut at its kinematic instants (a start, a stop, a
departure over the bow or the stern) and at its events (a loss of contact), the kernel of
each piece, its step count, the step budget, and the decayed rest of a long constant piece
(docs/model.md, "Numerical methods")."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..loads import kinematic_instants
from ..model import free_duration
from .arith import contact_force_gain, distinct_rows, step_exponential
from .blocks import Terms, block_terms
from .equations import Mode, first_order, mode_at, rate, take
from .kernels import KERNELS
from .kernels.states import longest
from .settings import SolverError
from .steps import GENERAL, PAPER, interp_spacing, rk_spacing, step_count

Array = NDArray[np.float64]

#: The kernels' codes in the plan and the records (their names in
#: :data:`shipmodel.solver.kernels.KERNELS`).
KERNEL_CODES: tuple[str, ...] = ("exact", "maps", "rk", "states")
EXACT, MAPS, RK, STATES = 0, 1, 2, 3
#: ``auto`` steps the state (``states``) instead of building step maps (``maps``) from this
#: size of the state on (a block's states; the paper's model, ``d = 4``, keeps the maps).
STATES_FROM = 5


def constant(lc, mode: Mode, theta_term: bool, terms: Terms | None) -> NDArray[np.bool_]:
    """Pieces with constant coefficients: no mass on the deck moves (each is parked, or gone;
    forces may move: they only change the right-hand side, a polynomial in ``t``), with
    ``theta_term`` no mass on the deck with a deck height (its term depends on the state), and
    the blocks' terms constant (their forcing at most quadratic)."""
    mass_on = mode.on & lc.is_mass
    const = ~(mass_on & mode.run).any(axis=1)
    if theta_term:
        const &= ~(mass_on & (lc.h != 0)).any(axis=1)
    if terms is not None:
        for a in (terms.Cx, terms.Ax, terms.Xq, terms.Xv, terms.dK, terms.dCd):
            if a is not None and a.shape[0] > 1:
                const &= ~(a[1:] != 0).reshape(-1, len(lc)).any(axis=0)
        for a in (terms.fx, terms.dF):
            if a is not None and a.shape[0] > 3:
                const &= ~(a[3:] != 0).reshape(-1, len(lc)).any(axis=0)
        if terms.singular is not None:
            const &= ~terms.singular
    return const


def kernel_codes(lc, mode: Mode, theta_term: bool, kernel: str, terms=None):
    """The kernel of each piece (:data:`KERNEL_CODES`) for the option ``kernel``
    (:data:`shipmodel.solver.kernels.OPTIONS`): ``auto`` steps a linear piece with moving
    masses by its maps without blocks, as states with them (:data:`STATES_FROM`; a long
    piece by its maps again, :func:`piece_steps`)."""
    const = constant(lc, mode, theta_term, terms)
    linear = np.ones(len(lc), bool)
    if theta_term:
        linear = ~(mode.on & lc.is_mass & (lc.h != 0)).any(axis=1)
    stepper = STATES if 4 + lc.n_extra >= STATES_FROM else MAPS
    nonconst = np.where(linear, stepper, RK) if kernel != "rk" else np.full(len(lc), RK)
    if kernel in ("maps", "states"):
        return np.where(linear, MAPS if kernel == "maps" else STATES, RK)
    return np.where(const, EXACT, nonconst)


@dataclass
class Plan:
    """The run of every case before any step: the static state ``y_st (d, N)``, the loads'
    departures ``leave (N, n_loads)`` [s], the end of the run ``t_run`` [s], the instants
    that cut it ``marks (N, M)`` [s] (inf padded), the integrator's and the interpolation's
    spacings ``x_step``, ``x_exact`` [rad] per case, the paper's model ``paper`` (its contact
    phase takes :func:`shipmodel.solver.steps.steps_for`'s steps ``n_paper``), the free
    window [s] and ``min_steps``."""

    y_st: Array
    leave: Array
    t_run: Array
    marks: Array
    x_step: Array
    x_exact: Array
    paper: NDArray[np.bool_]
    n_paper: NDArray[np.int64]
    window: Array
    min_steps: int


def plan_run(lc, settings, theta_term: bool, paper, n_paper, y_st: Array, scale=None) -> Plan:
    """The :class:`Plan` of the cases (the marks as the kinematic instants reached on the
    deck and the run's end; the spacings of the step rule's calibration of each case;
    ``scale``: the static response's scales, by default the initial state's)."""
    scale = y_st[:2] if scale is None else scale
    start, stop, leave = kinematic_instants(lc.x0, lc.v0, lc.acc, lc.t_start, lc.L[:, None])
    leave = np.where(lc.present, leave, np.inf)
    # only the instants reached on the deck: a stop beyond a departure is none
    instants = np.concatenate([start, stop, leave], axis=1)
    instants = np.where(np.concatenate([lc.present] * 3, axis=1), instants, np.inf)
    extra = [b.instants(lc) for b in lc.blocks]
    instants = np.concatenate([instants] + [x for x in extra if x is not None], axis=1)
    finite = np.where(np.isfinite(instants), instants, 0.0)
    t_last = finite.max(axis=1)
    all_leave = np.where(lc.present, np.isfinite(leave), True).all(axis=1)  # padding aside
    window = free_duration(lc, settings.free_periods)
    t_run = np.where(all_leave, np.maximum(t_last + window, 2.0 * t_last), t_last + window)
    marks = np.sort(np.column_stack([np.where(instants > 0, instants, np.inf), t_run]), axis=1)
    marks = np.where(marks <= t_run[:, None], marks, np.inf)
    # every step has rho h <= x_step [rad]: C (rho h)^8 rho T <= rtol over the whole run T
    # (rho at the start), the contact forces' gain tightening the target as for one load
    zero = np.zeros(len(lc))
    rho0 = rate(lc, mode_at(lc, zero, leave, np.zeros(lc.m.shape, np.int8)), zero)
    rtol_m = settings.rtol / contact_force_gain(rho0, scale[0], scale[1], lc)
    x_step = rk_spacing(rtol_m, rho0 * t_run, GENERAL.error_constant)
    x_step = np.minimum(np.minimum(x_step, GENERAL.max_step), interp_spacing(0.1 * rtol_m))
    x_exact = np.where(
        paper,
        interp_spacing(PAPER.interp_fraction * settings.rtol),
        min(interp_spacing(GENERAL.interp_fraction * settings.rtol), GENERAL.max_step),
    )
    return Plan(
        y_st, leave, t_run, marks, x_step, x_exact, paper, n_paper, window, settings.min_steps
    )


def piece_steps(lc, plan: Plan, rows, tc, tn, status, theta_term, kernel):
    """The mode of the pieces ``[tc, tn]`` [s] of the cases ``rows``, the blocks' terms,
    their kernels and step counts: every step has ``rho h`` [rad] within its kernel's spacing,
    ``rho`` the largest rate at both ends and the midpoint; the paper's contact phase its own
    count."""
    mode = mode_at(lc, 0.5 * (tc + tn), plan.leave[rows], status)
    terms = block_terms(lc, mode, tc)
    code = kernel_codes(lc, mode, theta_term, kernel, terms)
    rho = rate(lc, mode, np.stack([tc, 0.5 * (tc + tn), tn])).max(axis=0)
    x = np.zeros(len(lc))
    for c, name in enumerate(KERNEL_CODES):
        sel = code == c
        x[sel] = KERNELS[name].spacing(plan.x_step[rows], plan.x_exact[rows])[sel]
    n = step_count(rho * (tn - tc), x, plan.min_steps)
    if kernel == "auto":  # a long piece's steps by their maps (the piece's own choice)
        code = np.where((code == STATES) & (n > longest(4 + lc.n_extra)), MAPS, code)
    contact = plan.paper[rows] & (tc == 0) & mode.on.any(axis=1)
    return mode, terms, code, np.where(contact, plan.n_paper[rows], n)


def check_budget(lc, plan: Plan, theta_term: bool, kernel: str, max_steps: int):
    """Raise :class:`SolverError` for the first case whose run needs more than ``max_steps``
    steps: the moving pieces counted before any step is taken (a constant piece as many as its
    transient needs, known when it starts: counted then). Returns :func:`piece_steps`'s
    returns for the first piece of every case (the first round's)."""
    n_cases = len(lc)
    first = None
    planned = np.zeros(n_cases, np.int64)
    t_prev = np.zeros(n_cases)
    status = np.zeros(lc.m.shape, np.int8)
    for j in range(plan.marks.shape[1]):
        rows = np.nonzero(np.isfinite(plan.marks[:, j]) & (plan.marks[:, j] > t_prev))[0]
        if rows.size:
            sub, tn = take(lc, rows), plan.marks[rows, j]
            got = piece_steps(sub, plan, rows, t_prev[rows], tn, status[rows], theta_term, kernel)
            mode, _, code, n = got
            if j == 0 and rows.size == n_cases:
                first = got
            counted = mode.on.any(axis=1) & ((code != EXACT) | theta_term | plan.paper[rows])
            planned[rows] += np.where(counted, n, 0)
            t_prev[rows] = tn
    budget_error(planned, max_steps)
    return first


def budget_error(steps: NDArray[np.int64], max_steps: int, cases=None) -> None:
    """:class:`SolverError` naming the first case of ``steps`` beyond ``max_steps``."""
    if steps.size and steps.max() > max_steps:
        i = int(np.argmax(steps))
        case = i if cases is None else int(cases[i])
        raise SolverError(
            f"case {case} needs {int(steps[i])} steps over its run "
            f"(more than max_steps={max_steps})"
        )


def decay_time(lc, mode: Mode, t0: Array, y0: Array, scale, eps: float):
    """How long [s] after ``t0`` the transient of a constant-coefficient piece from ``y0``
    takes to stay below ``eps`` of the response's scale for good (inf for a hull without
    damping): with ``A = V diag(lambda) V^-1``, ``|y_h(t)| <= cond(V) exp(-sigma t) |y_h(0)|``
    in the scaled norm (``z`` by ``z_scale``, ``theta`` by ``theta_scale``, rates by the
    fastest rate ``rho`` too), ``sigma`` the slowest decay rate. Also returns
    :func:`shipmodel.solver.equations.first_order`'s returns at ``t0`` (for the kernel)."""
    particular = first_order(lc, mode, t0)
    (p0, _, _), a = particular
    rho = rate(lc, mode, t0)
    zs, ths = np.abs(scale[0]), np.abs(scale[1])
    d = np.stack([1.0 / zs, 1.0 / ths, 1.0 / (rho * zs), 1.0 / (rho * ths)])  # (4, N)
    yh = (y0 - p0) * d
    # the eigen-decomposition once per distinct (A, scales): a sweep's parked pieces share few
    key, inv = distinct_rows(np.concatenate([a.reshape(16, -1), d]).T)
    au, du = key[:, :16].reshape(-1, 4, 4), key[:, 16:]
    lam, vec = np.linalg.eig(au)
    cond = np.linalg.cond(vec * du[:, :, None])[inv]
    sigma = -lam.real.max(axis=1)[inv]
    amp = cond * np.sqrt((yh * yh).sum(axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t_d = np.log(np.maximum(amp / eps, 1.0)) / sigma
    return np.where((sigma > 0) & np.isfinite(t_d), t_d, np.inf), particular


def tail_state(lc, mode: Mode, t0: Array, t1: Array, y0: Array):
    """The rest ``[t0, t1]`` [s] of a constant-coefficient piece once its transient has
    decayed (:func:`decay_time`) as one exact step: the state at ``t1`` (the particular
    solution plus the transient propagated by ``exp(A (t1 - t0))``), and the particular
    polynomial at both ends ``(2, d, N)`` (the record's data, which the septic Hermite
    interpolant reproduces exactly: the transient left out is below a hundredth of rtol)."""
    (p0, p1, p2), a = first_order(lc, mode, t0)
    H = t1 - t0
    yp1 = p0 + p1 * H + p2 * H * H
    step = step_exponential(a * H)
    yh = y0 - p0
    y1 = yp1 + step[:, 0] * yh[0] + step[:, 1] * yh[1] + step[:, 2] * yh[2] + step[:, 3] * yh[3]
    return y1, np.stack([p0, yp1])
