"""Bad frequency data and impossible fits give one-line errors naming the column or setting.

Oracle: the data requirements of the Cummins model (docs/model.md): a row at ``omega = inf``
(``Ah_inf`` is needed directly), a grid without gaps, damping that is positive semi-definite
and has decayed at the highest frequency, data that start below the damping's peak, and a fit
that meets its tolerances within its largest order. Every error is a ``ValueError`` subclass
(``ParameterError``), which the pipeline turns into exit 2.
"""

from __future__ import annotations

import numpy as np
import pytest

from shipmodel import ParameterError
from shipmodel.radiation import (
    RadiationDataError,
    RadiationFitError,
    fit_state_space,
    radiation_data_from_table,
    radiation_model,
)

MASS, INERTIA = 88.1, 2030.0


def table(n: int = 30) -> dict[str, np.ndarray]:
    """A valid table: one resonator ``s / (s^2 + 2 zeta wk s + wk^2)`` times the matrix
    ``150 [[1, -0.5], [-0.5, 20]]`` (positive definite), in the paper's signs (``Bh12 = -e``,
    ``Ah12 = -d``) with ``a`` and ``A`` including the body's inertia. The coupling of ``Bh``
    and of ``Ah - Ah_inf`` carry the same factor, as a causal kernel needs."""
    w = np.geomspace(0.3, 40.0, n)
    den = (4.0 - w**2) ** 2 + (2 * 0.6 * 2.0 * w) ** 2
    b = 150.0 * 2 * 0.6 * 2.0 * w**2 / den
    ah = 150.0 * (4.0 - w**2) / den
    out = {
        "omega": np.r_[w, np.inf],
        "a": np.r_[MASS + 105.0 + ah, MASS + 105.0],
        "b": np.r_[b, 0.0],
        "A": np.r_[INERTIA + 2077.0 + 20 * ah, INERTIA + 2077.0],
        "B": np.r_[20 * b, 0.0],
        "d": np.r_[-29.0 + 0.5 * ah, -29.0],
        "D": np.r_[-29.0 + 0.5 * ah, -29.0],
        "e": np.r_[0.5 * b, 0.0],
        "E": np.r_[0.5 * b, 0.0],
    }
    return out


def build(tab, **kw):
    data = radiation_data_from_table(
        tab, body_mass=MASS, body_inertia=INERTIA, source="hydro.parquet"
    )
    return radiation_model(data, **kw)


def assert_one_line(err: pytest.ExceptionInfo, key: str) -> None:
    assert isinstance(err.value, ValueError) and isinstance(err.value, ParameterError)
    assert err.value.key == key
    text = str(err.value)
    assert "\n" not in text and text.startswith(f"{key}=") and "hydro.parquet" in text


def test_the_valid_table_builds_a_model():
    model = build(table())
    assert model.diagnostics.meets_tolerances
    # Mb split off a and A, Ah_inf from the inf row, the paper's signs (Ah12 = -d)
    assert np.allclose(model.Mb, np.diag([MASS, INERTIA]))
    assert np.allclose(model.Ah_inf, [[105.0, 29.0], [29.0, 2077.0]])


def test_a_table_without_the_inf_row_is_rejected():
    tab = {k: v[:-1] for k, v in table().items()}
    with pytest.raises(RadiationDataError, match="omega = inf is required") as err:
        build(tab)
    assert_one_line(err, "omega")


def test_two_inf_rows_are_rejected():
    tab = {k: np.r_[v, v[-1]] for k, v in table().items()}
    with pytest.raises(RadiationDataError, match="found 2") as err:
        build(tab)
    assert_one_line(err, "omega")


def test_a_gap_in_the_frequencies_is_rejected():
    tab = table(40)
    keep = np.r_[np.arange(0, 15), np.arange(22, 41)]  # 7 rows missing around 2 rad/s
    with pytest.raises(RadiationDataError, match="a gap in the frequencies") as err:
        build({k: v[keep] for k, v in tab.items()})
    assert_one_line(err, "omega")


def test_rows_in_any_order_are_sorted_and_a_repeated_frequency_is_rejected():
    tab = table()
    perm = np.random.default_rng(1).permutation(tab["omega"].size)
    a, b = build(tab), build({k: v[perm] for k, v in tab.items()})
    assert a.order == b.order and np.allclose(a.diagnostics.err_damping, b.diagnostics.err_damping)
    twice = {k: np.r_[v[:5], v[4:]] for k, v in tab.items()}
    with pytest.raises(RadiationDataError, match="more than once") as err:
        build(twice)
    assert_one_line(err, "omega")


@pytest.mark.parametrize("key", ["b", "B"])
def test_negative_damping_is_rejected(key):
    tab = table()
    tab[key] = tab[key].copy()
    tab[key][10] = -0.01 * np.max(tab[key])
    with pytest.raises(RadiationDataError, match="negative damping") as err:
        build(tab)
    assert_one_line(err, key)


def test_a_coupling_too_large_for_the_diagonal_is_negative_damping():
    # [[b, -e], [-E, B]] with e^2 > b B has a negative eigenvalue although b, B > 0
    tab = table()
    tab["e"] = 3.0 * np.sqrt(tab["b"] * tab["B"])
    tab["E"] = tab["e"]
    with pytest.raises(RadiationDataError, match="positive semi-definite") as err:
        build(tab)
    assert_one_line(err, "e")


def test_damping_that_has_not_decayed_is_rejected():
    tab = table()
    keep = tab["omega"] < 6.0  # the resonator's damping is still ~ 25 % of its peak
    keep[-1] = True
    with pytest.raises(RadiationDataError, match="has not decayed") as err:
        build({k: v[keep] for k, v in tab.items()})
    assert_one_line(err, "omega")


def test_data_that_start_above_the_damping_peak_are_rejected():
    tab = table()
    keep = tab["omega"] > 2.5
    with pytest.raises(RadiationDataError, match="lower frequencies") as err:
        build({k: v[keep] for k, v in tab.items()})
    assert_one_line(err, "omega")


@pytest.mark.parametrize(
    "change, key, match",
    [
        (lambda t: t.pop("E"), "E", "column is missing"),
        (lambda t: t["a"].__setitem__(3, np.nan), "a", "not finite"),
        (lambda t: t["omega"].__setitem__(0, 0.0), "omega", "must be > 0"),
        (lambda t: t["omega"].__setitem__(0, -1.0), "omega", "must be > 0"),
        (lambda t: t["a"].__setitem__(-1, np.nan), "a", "not finite at omega = inf"),
    ],
)
def test_malformed_tables_are_rejected(change, key, match):
    tab = {k: v.copy() for k, v in table().items()}
    change(tab)
    with pytest.raises(RadiationDataError, match=match) as err:
        build(tab)
    assert_one_line(err, key)


def test_too_few_frequencies_are_rejected():
    tab = table(6)
    with pytest.raises(RadiationDataError, match="at least 8") as err:
        build(tab)
    assert_one_line(err, "omega")


def test_a_fit_that_cannot_meet_its_accuracy_at_the_maximum_order_is_rejected():
    # A coupling whose damping and added inertia carry opposite factors is not the transform
    # of any causal kernel (Kramers-Kronig): no stable rational fit meets 2 %.
    tab = table()
    tab["e"], tab["E"] = -tab["e"], -tab["E"]
    data = radiation_data_from_table(
        tab, body_mass=MASS, body_inertia=INERTIA, source="hydro.parquet"
    )
    with pytest.raises(RadiationFitError, match="no realisation up to 12 states") as err:
        fit_state_space(data, max_order=12)
    assert_one_line(err, "max_order")
    assert "the best, order" in str(err.value)


@pytest.mark.parametrize("key, value", [("tol_damping", 0.0), ("max_order", 0),
                                        ("passivity_tol", float("nan"))])  # fmt: skip
def test_bad_fit_settings_are_rejected(key, value):
    data = radiation_data_from_table(table(), body_mass=MASS, body_inertia=INERTIA)
    with pytest.raises(RadiationFitError) as err:
        fit_state_space(data, **{key: value})
    assert err.value.key == key and "\n" not in str(err.value)
