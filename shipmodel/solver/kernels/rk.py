"""The ``rk`` kernel: fixed-step DOP853 with its dense output, for any equations."""

from __future__ import annotations

import numpy as np
from scipy.integrate import DOP853

from ..arith import weighted_sum
from ..equations import accel_from, block_rhs, coefficients
from . import PieceKernel, Round, Samples, sample_times

# the DOP853 tableau (scipy's public class attributes): 12 stages of a step, the 13th the
# first-same-as-last at the step's end, 3 more for the dense output; _A (16, 16) and _C (16,)
# the extended tableau's rows and nodes
_N_STAGES = DOP853.n_stages
_A = np.zeros((_N_STAGES + 1 + len(DOP853.A_EXTRA), DOP853.A_EXTRA.shape[1]))
_A[:_N_STAGES, :_N_STAGES] = DOP853.A
_A[_N_STAGES, :_N_STAGES] = DOP853.B
_A[_N_STAGES + 1 :] = DOP853.A_EXTRA
_C = np.concatenate([DOP853.C, [1.0], DOP853.C_EXTRA])
_COEF_BLOCK = 400_000  # (stage time, case, load) entries of the coefficients computed at once


class RKKernel(PieceKernel):
    """``n`` DOP853 steps of the equations as they are (eq. 16's ``h theta theta''`` makes
    them quadratic in the state), the scipy tableau applied elementwise to every case of a
    group; the coefficients at every stage time of a block of steps computed at once (they
    depend on the time only). Returns the accelerations at the samples and the dense output
    of scipy's ``Dop853DenseOutput``."""

    name = "rk"
    hermite = False

    def spacing(self, x_rk, x_int):
        return x_rk

    def solve(self, rd: Round, plan) -> list[Samples]:
        return [self._group(rd, n, g) for n, g in plan]

    def _group(self, rd: Round, n: int, g) -> Samples:
        lc, mode, terms = rd.group(g)
        A, B, C, D = _A, DOP853.B, _C, DOP853.D
        y0, t0 = rd.y0[:, g], rd.t0[g]
        d, nb = y0.shape
        ts, h = sample_times(t0, rd.t1[g], n)
        Y = np.empty((n + 1, d, nb))
        acc = np.empty((n + 1, 2, nb))
        dense = np.empty((n, 7, d, nb))
        Y[0] = y0
        n_ext = len(_C)
        K = np.empty((n_ext, d, nb))
        block = max(1, _COEF_BLOCK // (n_ext * nb * max(1, lc.n_loads)))
        theta_term = rd.theta_term

        def f(cf_at, t, y, out):
            extra = None
            if terms is not None:
                extra = block_rhs(terms, t - t0, (y[0], y[1]), (y[2], y[3]), y[4:])
            out[0], out[1] = y[2], y[3]
            out[2], out[3], *xd = accel_from(lc, cf_at, y, theta_term, extra)
            if xd:
                out[4:] = xd[0]

        f(coefficients(lc, mode, ts[0], theta_term), ts[0], Y[0], K[0])
        cf, st, k_lo = [], None, 0
        for k in range(n):
            if k == k_lo + block or k == 0:
                k_lo = k
                kk = np.arange(k, min(n, k + block))
                st = ts[kk][:, None, :] + C[None, :, None] * h[None, None, :]
                st[:, _N_STAGES] = ts[kk + 1]
                cf = coefficients(lc, mode, st, theta_term)
            j = k - k_lo
            y = Y[k]
            for s in range(1, _N_STAGES):
                f([x[j, s] for x in cf], st[j, s], y + h * weighted_sum(A[s, :s], K[:s]), K[s])
            Y[k + 1] = y + h * weighted_sum(B, K[:_N_STAGES])
            f([x[j, _N_STAGES] for x in cf], st[j, _N_STAGES], Y[k + 1], K[_N_STAGES])
            for s in range(_N_STAGES + 1, n_ext):
                f([x[j, s] for x in cf], st[j, s], y + h * weighted_sum(A[s, :s], K[:s]), K[s])
            dy = Y[k + 1] - y
            dense[k, 0] = dy
            dense[k, 1] = h * K[0] - dy
            dense[k, 2] = 2.0 * dy - h * (K[_N_STAGES] + K[0])
            for i in range(4):
                dense[k, 3 + i] = h * weighted_sum(D[i], K)
            acc[k] = K[0, 2:4]
            K[0] = K[_N_STAGES]  # first-same-as-last
        acc[n] = K[0, 2:4]
        return Samples(ts, Y, acc, dense)
