"""A ship given by its hull (``ship.hull``): the :class:`shipmodel.strip.Hull` of the config
node, and the ship strip theory makes of it (eq. 3), each error a :class:`ConfigError`
naming the config key."""

from __future__ import annotations

import copy
from typing import Any

from shipmodel import ParameterError
from shipmodel.strip import Hull, StripError, strip_coefficients

from .errors import ConfigError, ship_config_error
from .spec import ShipPoint

__all__ = ["HULL_FORMS", "build_hull", "hull_point", "hull_points_or_errors"]


#: Hull forms of ``ship.hull.form`` and the config keys each takes besides the common ones.
HULL_FORMS: dict[str, tuple[str, ...]] = {
    "table": ("L", "table"),
    "box": ("L", "beam", "draft", "n"),
    "wigley": ("L", "beam", "draft", "n"),
    "parametric": ("L", "beam", "draft", "Cb", "Cwp", "LCB", "LCF", "n"),
}
_HULL_COMMON = ("Lg", "k_yy", "rho_w", "g0", "KG")
_HULL_FORM_KEYS = ("L", "beam", "draft", "Cb", "Cwp", "LCB", "LCF", "n", "table")
_HULL_REQUIRED = {"table": ("L", "table"), "parametric": ("L", "beam", "draft", "Cb", "Cwp", "LCB")}


def _frequency_rule(value: Any) -> str | float:
    """``ship.hull.frequency``: ``natural``, ``inf`` or a frequency > 0 [rad/s]."""
    if isinstance(value, str) and value in ("natural", "inf"):
        return value
    if isinstance(value, int | float) and not isinstance(value, bool) and value > 0:
        return float(value)
    raise ConfigError(
        "ship.hull.frequency", value, "expected natural, inf or a frequency > 0 [rad/s]"
    )


def build_hull(hull: dict[str, Any], units: str) -> Hull:
    """The :class:`shipmodel.strip.Hull` of a ``ship.hull`` node (plain dict).

    Raises
    ------
    ConfigError
        An unknown form, a key the form needs left null, or one it does not take set.
    ParameterError
        A value the hull rejects (raised by ``shipmodel.strip.Hull``).
    """
    form = hull.get("form")
    if form not in HULL_FORMS:
        raise ConfigError("ship.hull.form", form, f"expected one of {list(HULL_FORMS)}")
    table = hull.get("table") or {}
    given = {k: hull.get(k) for k in _HULL_FORM_KEYS}
    given["table"] = table if any(table.get(k) for k in ("x", "beam", "draft", "sigma")) else None
    for k, v in given.items():
        if v is not None and k not in HULL_FORMS[form]:
            raise ConfigError(f"ship.hull.{k}", v, f"the {form} form does not take it")
    for k in _HULL_REQUIRED.get(form, ("L", "beam", "draft")):
        if given[k] is None:
            need = "ship.hull.table.x, beam, draft and sigma" if k == "table" else "it"
            raise ConfigError(f"ship.hull.{k}", None, f"the {form} form needs {need}")
    fields_ = {k: hull[k] for k in _HULL_COMMON if hull.get(k) is not None}
    fields_["units"] = units
    n = {} if hull.get("n") is None else {"n": int(hull["n"])}
    if form == "table":
        t = table
        for k in ("beam", "draft", "sigma"):
            if len(t[k]) != len(t["x"]):
                raise ConfigError(
                    f"ship.hull.table.{k}",
                    t[k],
                    f"expected one value per station of ship.hull.table.x ({len(t['x'])})",
                )
        return Hull(
            x=tuple(t["x"]),
            beam=tuple(t["beam"]),
            draft=tuple(t["draft"]),
            sigma=tuple(t["sigma"]),
            L=hull["L"],
            form="table",
            **fields_,
        )
    if form == "box":
        return Hull.box(hull["L"], hull["beam"], hull["draft"], **n, **fields_)
    if form == "wigley":
        return Hull.wigley(hull["L"], hull["beam"], hull["draft"], **n, **fields_)
    if hull.get("LCF") is not None:
        fields_["LCF"] = hull["LCF"]
    return Hull.parametric(
        hull["L"], hull["beam"], hull["draft"], hull["Cb"], hull["Cwp"], hull["LCB"], **n, **fields_
    )


def _hull_key(err_key: str, form: str) -> str:
    """The config key (under ``ship``) of a hull's ParameterError key."""
    if form == "table" and err_key in ("x", "beam", "draft", "sigma"):
        return f"hull.table.{err_key}"
    if err_key in ("omega", "frequency"):
        return "hull.frequency"
    if form != "table" and err_key in ("B", "T"):
        return {"B": "hull.beam", "T": "hull.draft"}[err_key]
    if err_key == "units":
        return "units"
    if err_key == "LCB" or err_key in _HULL_COMMON or err_key in HULL_FORMS.get(form, ()):
        return f"hull.{err_key}"
    return "hull.form"  # a station the form generated (e.g. a section no Lewis form fits)


def hull_point(raw: dict[str, Any], values: dict[str, float], sk: str) -> ShipPoint:
    """The ship of a hull: eq. (3) by strip theory at the hull's frequency rule."""
    hull_raw = raw["hull"]
    form = str(hull_raw.get("form"))
    try:
        rule = _frequency_rule(hull_raw.get("frequency"))
    except ConfigError as err:
        raise ship_config_error("hull.frequency", err.value, err.allowed, values, sk) from None
    try:
        hull = build_hull(hull_raw, str(raw["units"]))
        strip = strip_coefficients(hull, frequency=rule)
    except ParameterError as err:
        key = _hull_key(err.key, form)
        if key == "hull.form":
            raise ship_config_error(key, form, str(err), values, sk) from None
        raise ship_config_error(key, err.value, err.allowed, values, sk) from None
    except StripError as err:
        raise ship_config_error("hull.frequency", rule, str(err), values, sk) from None
    return ShipPoint(strip.ship, dict(values), hull, strip, copy.deepcopy(hull_raw))


def hull_points_or_errors(
    jobs: list[tuple[dict[str, Any], dict[str, float], str]],
) -> list[ShipPoint | tuple[str, Any, str]]:
    """:func:`hull_point` of each ``(raw, values, sweep key)`` (in any process): the point, or
    the ConfigError's ``(key, value, allowed)`` (returned, not raised, so that it crosses a
    process boundary intact)."""
    out: list[ShipPoint | tuple[str, Any, str]] = []
    for raw, values, sk in jobs:
        try:
            out.append(hull_point(raw, values, sk))
        except ConfigError as err:
            out.append((err.key, err.value, err.allowed))
    return out
