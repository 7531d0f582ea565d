"""The DOP853 step maps of a linear system, for a state of any size.

For a system that is linear in the state, ``y' = s A(x) y`` with the augmented state
``y = [z, theta, z', theta', x, 1]`` (``x`` the blocks' states) and
``A = [[0, I, 0, 0], [W, V, X, w], [Xq, Xv, Ax, fx], [0, 0, 0, 0]]`` (``W = -M^-1 K``,
``V = -M^-1 Cd``, ``X = -M^-1 Cx``, ``w = M^-1 F``, eqs. 1-2 solved for the accelerations;
the blocks' rows after them), the stages of one DOP853 step applied to the identity give the
step map itself: ``K_i = s A(x_i) S_i``, ``S_i = I + h sum_j a_ij K_j`` and
``Phi = I + h sum_i b_i K_i``. ``x`` is the independent variable (the time [s], ``s = 1``),
``h`` the step in it.

A map is ``(d, d + 1)`` per step (``d = 4 + nx``): its last row, ``[0, ..., 0, 1]``, is not
stored. Every entry's arithmetic is elementwise over the steps, in a fixed order
(:func:`shipmodel.solver.arith.weighted_sum_into`), so that a step's map never depends on the
steps built beside it; without blocks it is the 4 x 5 map of the paper's model.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import DOP853

from .arith import weighted_sum_into

__all__ = ["NODES", "N_STAGES", "step_maps_into"]

Array = NDArray[np.float64]

#: The stages of a step (the dense output's three extra ones are not needed for a map).
N_STAGES: int = len(DOP853.B)
#: The stages' nodes ``c_i``: stage ``i`` of a step from ``x`` is at ``x + c_i h``.
NODES: Array = np.asarray(DOP853.C[:N_STAGES], float)


def step_maps_into(
    coef: Array,
    h: Array,
    out: Array,
    scale: Array | None = None,
    scratch: tuple[Array, Array, Array] | None = None,
    blocks=None,
) -> Array:
    """The DOP853 step maps of a block of steps, written into ``out``.

    Parameters
    ----------
    coef : ``(N_STAGES, d - 2, d + 1, *E)``, the rows of ``A`` below the first two at every
        stage of every step (for ``z''``, ``theta''`` and each block state: its coefficients
        on ``z, theta, z', theta', x`` and the constant) [1/s^2, 1/s in the variable's
        units], ``E`` the steps' shape
    h : ``E``, the steps' lengths in the independent variable
    out : ``(d, d + 1, *E)``, the maps (the first ``d`` rows of the augmented ``Phi``)
    scale : ``E`` or None, the factor ``s`` of ``y' = s A y`` (None: 1, no product)
    scratch : flat work arrays of at least ``N_STAGES * out.size``, ``out.size`` and
        ``out.size`` entries, reused from block to block by a caller that builds many (a fresh
        large array costs its page faults again); None allocates them
    blocks : None, or a callable ``blocks(i, rs, x, out)`` that writes the rows of the blocks'
        states of ``K_i`` (``out (d - 4, d + 1, *E)``) from the rows ``rs`` of ``S_i`` (``x``:
        its rows of the blocks' states): ``coef`` then holds the two acceleration rows alone
        (``(N_STAGES, 2, d + 1, *E)``), the blocks' rows sparse and constant in their piece

    Returns
    -------
    out
    """
    a_tab, b_tab = DOP853.A, DOP853.B
    shape, size = out.shape, out.size
    d = shape[0]
    if scratch is None:
        scratch = (np.empty(N_STAGES * size), np.empty(size), np.empty(size))
    # no temporaries of the maps' size: the stages, S_i and a product, in the scratch
    ks = scratch[0][: N_STAGES * size].reshape(N_STAGES, *shape)
    S, tmp = scratch[1][:size].reshape(shape), scratch[2][:size].reshape(shape)
    for i in range(N_STAGES):
        G, Ki = coef[i], ks[i]
        if i == 0:
            _first_stage(G, Ki, scale, blocks)
            continue
        # S_i by parts: rows 2-3 straight into K_i's rows 0-1 (the velocity rows of A copy
        # them), rows 0-1 (whose stage terms are the K_j's rows 0-1) and the blocks' rows
        # into S
        for lo, dst in ((2, Ki[0:2]), (0, S[0:2])):
            weighted_sum_into(dst, tmp[0:2], a_tab[i, :i], ks[:, lo : lo + 2])
            dst *= h
            dst[0, lo] += 1.0
            dst[1, lo + 1] += 1.0
        if d > 4:
            weighted_sum_into(S[4:], tmp[4:], a_tab[i, :i], ks[:, 4:])
            S[4:] *= h
            for r in range(4, d):
                S[r, r] += 1.0
        # K_i's rows 2 to d - 1 at once: sum_j (row j of S_i) G_j, then the constant (with
        # blocks: the acceleration rows so, the blocks' own rows by theirs)
        rs = (S[0], S[1], Ki[0], Ki[1], *S[4:])
        hi = d if blocks is None else 4
        np.multiply(rs[0][None], G[:, 0, None], out=Ki[2:hi])
        for j in range(1, d):
            np.multiply(rs[j][None], G[:, j, None], out=tmp[2:hi])
            Ki[2:hi] += tmp[2:hi]
        Ki[2:hi, d] += G[:, d]
        if blocks is not None:
            blocks(i, rs, S[4:], Ki[4:])
        if scale is not None:
            Ki *= scale
    if out.flags.c_contiguous:
        weighted_sum_into(out, tmp, b_tab, ks)
        out *= h
    else:  # a strided view: the sum in the contiguous scratch, then one pass into it
        weighted_sum_into(S, tmp, b_tab, ks)
        np.multiply(S, h, out=out)
    for r in range(d):
        out[r, r] += 1.0
    return out


def _first_stage(G: Array, K0: Array, scale: Array | None, blocks) -> None:
    """``K_0 = s A(x_0)`` itself (``S_0 = I``) into ``K0``, from the rows ``G`` below the
    first two (with ``blocks``: the acceleration rows, and the blocks' rows from theirs)."""
    d = K0.shape[0]
    K0[0:2] = 0.0
    K0[0, 2] = K0[1, 3] = 1.0 if scale is None else scale
    if blocks is not None:
        if scale is not None:  # no caller scales a system with blocks: not implemented
            raise NotImplementedError("step maps with blocks and a scale")
        eye = np.eye(d + 1)[:d, :, None]
        K0[2:4] = G
        blocks(0, tuple(eye), eye[4:], K0[4:])
    elif scale is None:
        K0[2:] = G
    else:
        np.multiply(G, scale, out=K0[2:])
