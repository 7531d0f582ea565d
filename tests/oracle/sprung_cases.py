"""The cases of the sprung-load oracle (``tests/oracle/sprung_oracle.npz``, written by
``python -m tests.oracle.sprung_generate``): one of each kind the production solver's sprung
block must handle, on the paper's hull (docs/model.md, "Sprung loads")."""

from __future__ import annotations

import numpy as np

from shipmodel import paper_ship
from shipmodel.loads import DeckLoad

_SHIP = paper_ship()

#: The series' grid: tau = t / t1 over the contact phase, its end (a departure) left out (at
#: an instant the reference gives the state after it, the solver the piece that ends there).
TAU = np.linspace(0.0, 1.0, 61)[:-1]
#: The production solver's accuracy target in the comparison.
RTOL = 1e-8

GEAR = dict(k=2.0e4, c=360.0)  # the carrier landing's gear (conf/load/carrier_landing.yaml)
CASES: dict[str, list[DeckLoad]] = {
    # the carrier landing: touch-down at the design sink rate, arrested, driven
    "touchdown_arrested": [
        DeckLoad("mass", 10.0, 0.5, v0=25.0, a=-30.0, h=1.0, driven=True, gear=GEAR,
                 touchdown=dict(t=0.0, sink_rate=3.3)),
    ],  # fmt: skip
    # a soft damped gear with half the weight carried by lift: one bounce, then two
    "one_bounce": [
        DeckLoad("mass", 10.0, 2.0, v0=10.0, gear=dict(k=5.0e3, c=100.0, lift=0.5),
                 touchdown=dict(t=0.05, sink_rate=4.0)),
    ],  # fmt: skip
    "two_bounces": [
        DeckLoad("mass", 10.0, 2.0, v0=10.0, gear=dict(k=5.0e3, c=50.0, lift=0.5),
                 touchdown=dict(t=0.05, sink_rate=4.0)),
    ],  # fmt: skip
    # an undamped gear bouncing with lift: the massless wheel follows the sprung mass
    "undamped_bounces": [
        DeckLoad("mass", 10.0, 2.0, v0=5.0, gear=dict(k=2.0e3, lift=0.9),
                 touchdown=dict(t=0.1, sink_rate=3.0)),
    ],  # fmt: skip
    # several loads: a standing gear, a gear touching down later, a parked rigid mass
    "several": [
        DeckLoad("mass", 6.0, 2.0, v0=10.0, gear=dict(k=5.0e3, c=100.0)),
        DeckLoad("mass", 10.0, 5.0, v0=15.0, gear=GEAR, touchdown=dict(t=0.3, sink_rate=2.0)),
        DeckLoad("mass", 5.0, 12.0),
    ],
    # a catapult launch on a gear: parked, then driven forward from t_start
    "launch": [
        DeckLoad("mass", 10.0, 1.0, a=20.0, t_start=0.2, h=1.0, driven=True, gear=GEAR),
    ],
    # a rigid mass too fast for the deck (it loses contact) beside a geared one
    "loss_of_contact": [
        DeckLoad("mass", 0.3 * _SHIP.a, 0.0, v0=3.0 * np.sqrt(_SHIP.L * _SHIP.g0)),
        DeckLoad("mass", 10.0, 3.0, v0=12.0, gear=GEAR),
    ],
    # an unsprung mass: the wheel's plastic impact at the touch-down
    "unsprung": [
        DeckLoad("mass", 10.0, 1.0, v0=15.0, gear=dict(k=2.0e4, c=360.0, m_unsprung=1.0),
                 touchdown=dict(t=0.1, sink_rate=3.3)),
    ],  # fmt: skip
}
