"""``auto``'s kernel of every piece (:func:`shipmodel.solver.pieces.piece_steps`) against the
rule, computed here from each piece's own steps as the solver's records show them.

The rule (docs/model.md, "Numerical methods"; :mod:`shipmodel.solver.kernels.states`): a
piece with constant coefficients (no mass moving on the deck) is solved exactly (``exact``);
a piece with a mass moving on the deck is stepped by DOP853, with a state of ``d > 4`` (a
block of extra states: here the exact three-resonator radiation kernel, ``d = 10``) as states
(``states``) when the piece has at most :func:`shipmodel.solver.kernels.states.longest`
``(d)`` steps and as step maps (``maps``) beyond; the paper's model (``d = 4``, no block)
always by its maps. The choice is each piece's own: a case's numbers do not depend on the
cases of its batch.

Oracle: the records of the run (:func:`shipmodel.solver.driver.solve_records`: one per step,
with the kernel that took it, ``KERNEL_CODES``, its piece, its mode): each piece's step count
is the number of its records (every piece here runs to its end: no loss of contact, checked),
whether a mass moves on it is its loads' mode and kinds, and ``d`` is the size of its
recorded state. ``min_steps = 64`` puts pieces at exactly ``longest(10) = 64`` steps (the step
ladder holds no count between 64 and 91, so the threshold is checked on both sides of it).
Exact comparisons: kernel codes and step counts are integers; the case alone against its
batch is bit for bit (rtol = 0), as the solver's docstring promises.
"""

from __future__ import annotations

import numpy as np
import pytest

from shipmodel import LoadCases, SolverSettings, paper_ship, solve
from shipmodel.loads import DeckLoad
from shipmodel.radiation_block import with_radiation
from shipmodel.solver.driver import solve_records
from shipmodel.solver.kernels.states import longest
from shipmodel.solver.pieces import KERNEL_CODES
from tests.oracle.generate_cummins import exact_model

SHIP = paper_ship()  # L = 19.2 ft
TAU = np.linspace(0.0, 2.0, 41)
EXACT, MAPS, STATES = (KERNEL_CODES.index(k) for k in ("exact", "maps", "states"))

#: Pieces from 8 to 1,024 steps at rtol 1e-8 (a slower mass spans more periods: more steps).
CASES = {
    "force": [DeckLoad("force", 10.0, 0.0, v0=20.0)],  # constant coefficients: exact
    "fast": [DeckLoad("mass", 10.0, 0.0, v0=40.0)],
    # accelerating over the last 1.2 ft: not the paper's calibration, few steps
    "brief": [DeckLoad("mass", 10.0, 18.0, v0=30.0, a=5.0)],
    "medium": [DeckLoad("mass", 10.0, 0.0, v0=5.0)],
    "slower": [DeckLoad("mass", 10.0, 0.0, v0=2.5)],  # 91 steps with d = 10, min_steps 64
    "slow": [DeckLoad("mass", 10.0, 0.0, v0=0.5)],
    # a mass parked until t = 1 s beside one braking to a stop: moving pieces, then a
    # parked one (exact) after the first has left over the bow
    "parked": [
        DeckLoad("mass", 10.0, 10.0, a=5.0, t_start=1.0),
        DeckLoad("mass", 10.0, 15.0, v0=-2.0, a=1.0),
    ],  # fmt: skip
}


def _cases(names, blocks: bool) -> LoadCases:
    lc = LoadCases.from_cases(SHIP, [CASES[k] for k in names])
    return with_radiation(lc, exact_model()) if blocks else lc


def _pieces(lc: LoadCases, settings: SolverSettings) -> list[dict]:
    """Every piece of the run as its records show it: its case, its steps, its kernels,
    whether a mass moves on the deck during it, and the size of its state."""
    rec, _, _ = solve_records(lc, settings)
    d = rec.piece_y0.shape[0]
    out = []
    for p in np.unique(rec.piece):
        r = np.nonzero(rec.piece == p)[0]
        case = int(rec.case[r[0]])
        assert (rec.case[r] == case).all()
        assert np.array_equal(rec.t_end[r], rec.t0[r] + rec.h[r])  # no step cut: all taken
        on, run = rec.mode.on[r[0]], rec.mode.run[r[0]]
        assert (rec.mode.on[r] == on).all() and (rec.mode.run[r] == run).all()
        moving = bool((on & run & lc.is_mass[case]).any())
        out.append(dict(case=case, n=r.size, kernels=set(rec.kernel[r].tolist()),
                        moving=moving, d=d, t0=float(rec.t0[r[0]])))  # fmt: skip
    return out


def _rule(piece: dict) -> int:
    """The kernel the rule gives a piece (module docstring), from its own records."""
    if not piece["moving"]:
        return EXACT
    if piece["d"] == 4:
        return MAPS
    return STATES if piece["n"] <= longest(piece["d"]) else MAPS


def test_longest_is_the_documented_law_at_the_tested_sizes():
    """``longest(d) = 512 (d / 20)^3`` (its docstring and ``_LONGEST``): 64 at ``d = 10``,
    the size of this file's cases, a count on the step ladder."""
    assert longest(10) == 64 and longest(20) == 512


@pytest.mark.parametrize("min_steps", [8, 64])
def test_auto_takes_states_up_to_longest_steps_and_maps_beyond(min_steps):
    pieces = _pieces(
        _cases(list(CASES), blocks=True), SolverSettings(rtol=1e-8, min_steps=min_steps)
    )
    assert {p["d"] for p in pieces} == {10}
    for p in pieces:
        assert p["kernels"] == {_rule(p)}, p
    kinds = {_rule(p) for p in pieces}
    assert kinds == {EXACT, MAPS, STATES}  # each branch of the rule taken
    n_states = [p["n"] for p in pieces if _rule(p) == STATES]
    n_maps = [p["n"] for p in pieces if _rule(p) == MAPS]
    assert min(n_maps) > 64 and max(n_maps) > 2 * 64
    if min_steps == 64:  # the threshold itself: 64 steps by states, the next count by maps
        assert max(n_states) == 64 and min(n_maps) <= 128  # (91: the ladder's next count)
    else:
        assert min(n_states) < 16


def test_the_papers_model_goes_by_its_maps_at_any_length():
    """Without blocks (``d = 4``) every moving piece by its maps, short or long (with
    ``min_steps = 2`` pieces of at most ``longest(4) = 4`` steps too)."""
    for min_steps in (2, 8, 64):
        pieces = _pieces(
            _cases(list(CASES), blocks=False), SolverSettings(rtol=1e-8, min_steps=min_steps)
        )
        assert {p["d"] for p in pieces} == {4}
        for p in pieces:
            assert p["kernels"] == {_rule(p)}, p
        moving = [p["n"] for p in pieces if p["moving"]]
        assert min(moving) <= (4 if min_steps == 2 else 64) and max(moving) > 512
        assert {_rule(p) for p in pieces} == {EXACT, MAPS}


def _fields(res) -> dict[str, np.ndarray]:
    out = {f"metrics/{k}": v for k, v in res.metrics.items()}
    out.update({f"load_metrics/{k}": v for k, v in res.load_metrics.items()})
    out.update({f"series/{k}": v for k, v in res.series.items()})
    out.update({f"load_series/{k}": v for k, v in res.load_series.items()})
    return out


@pytest.mark.parametrize("min_steps", [8, 64])
def test_a_short_piece_case_beside_a_long_piece_case_equals_it_alone(min_steps):
    """The fast mass's one piece (``states``) beside the slow mass's (``maps``): in one
    batch, each case's pieces keep their own kernel and steps, and its results are bit for
    bit those it gets alone."""
    settings = SolverSettings(rtol=1e-8, min_steps=min_steps)
    names = ["fast", "slow"]
    both = _cases(names, blocks=True)
    batch = _pieces(both, settings)
    assert {(p["case"], frozenset(p["kernels"])) for p in batch} == {
        (0, frozenset({STATES})), (1, frozenset({MAPS}))
    }  # fmt: skip
    whole = _fields(solve(both, settings, TAU))
    for i, name in enumerate(names):
        lc = _cases([name], blocks=True)
        alone = _pieces(lc, settings)
        mine = [p for p in batch if p["case"] == i]
        key = ("n", "kernels", "moving", "t0")
        assert [{k: p[k] for k in key} for p in alone] == [{k: p[k] for k in key} for p in mine]
        for k, v in _fields(solve(lc, settings, TAU)).items():
            np.testing.assert_array_equal(v, np.asarray(whole[k])[i : i + 1], err_msg=f"{k} {name}")
