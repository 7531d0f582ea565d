"""The Table 1 hull of the Cummins tests: its ship as stored with the Cummins references
(``cummins_reference.npz``, the ``ship1_`` fields) and the radiation model fitted to its
stored strip table (``radiation_table1.npz``), read without strip theory's seconds."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shipmodel import ShipParameters
from shipmodel.radiation import COLUMNS, RadiationModel, radiation_data_from_table, radiation_model

ORACLE = Path(__file__).parent


def table1_ship_and_fit() -> tuple[ShipParameters, RadiationModel]:
    """The Table 1 hull's ship and the fit of its stored strip table (default settings)."""
    with np.load(ORACLE / "radiation_table1.npz") as z:
        tab = {k: z[k] for k in z.files}
    with np.load(ORACLE / "cummins_reference.npz") as z:
        fields = {k[len("ship1_") :]: float(z[k]) for k in z.files if k.startswith("ship1_")}
    data = radiation_data_from_table(
        {k: tab[k] for k in COLUMNS}, body_mass=float(tab["body_mass"]),
        body_inertia=float(tab["body_inertia"]), source="table1",
    )  # fmt: skip
    return ShipParameters(**fields), radiation_model(data)
