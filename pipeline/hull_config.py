"""A ship given by its hull (``ship.hull``): the hull of the config node (a
:class:`shipmodel.strip.Hull` of stations, or a :class:`shipmodel.hydro.MeshHull` read from a
mesh file), and the ship its method makes of it: strip theory (eq. 3) or the panel code
(``ship.hull.method: bem``), each error a :class:`ConfigError` naming the config key."""

from __future__ import annotations

import contextlib
import copy
import logging
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from shipmodel import ParameterError
from shipmodel.hydro import BemUnavailable, MemoryStore, MeshHull, coefficients
from shipmodel.hydro.bem import capytaine, mesh_hull
from shipmodel.strip import Hull, StripError, strip_coefficients

from .bem_store import DiskStore, RecordingStore
from .errors import ConfigError, ship_config_error
from .spec import ShipPoint

__all__ = ["HULL_FORMS", "HydroRun", "build_hull", "hull_point", "hull_points_or_errors",
           "keep_solutions"]


@dataclass(frozen=True)
class HydroRun:
    """How the panel code runs for the hulls of a study (``ship.hull.method: bem``).

    Attributes
    ----------
    store : where its solutions are kept (a :class:`pipeline.bem_store.DiskStore`, or None:
        in memory, for one hull)
    mapper : how one hull's frequencies are spread over processes (a
        :data:`pipeline.ships.Mapper`; None: here, one after another)
    record : the store is read only and what is solved is returned with each point
        (:attr:`ShipPoint.solutions`), for the parent to save: a worker's way
    """

    store: DiskStore | None = None
    mapper: Any = None
    record: bool = False


#: Hull forms of ``ship.hull.form`` and the config keys each takes besides the common ones.
HULL_FORMS: dict[str, tuple[str, ...]] = {
    "table": ("L", "table"),
    "box": ("L", "beam", "draft", "n"),
    "wigley": ("L", "beam", "draft", "n"),
    "parametric": ("L", "beam", "draft", "Cb", "Cwp", "LCB", "LCF", "n"),
    "mesh": ("L", "mesh"),
}
_HULL_COMMON = ("Lg", "k_yy", "rho_w", "g0", "KG")
_HULL_FORM_KEYS = ("L", "beam", "draft", "Cb", "Cwp", "LCB", "LCF", "n", "table", "mesh")
_HULL_REQUIRED = {"table": ("L", "table"), "parametric": ("L", "beam", "draft", "Cb", "Cwp", "LCB"),
                  "mesh": ("L", "mesh")}  # fmt: skip
#: The panel code's options under ``ship.hull.bem`` (their ParameterError keys are the same).
_BEM_KEYS = ("panels", "panel_size", "lid")


def _frequency_rule(value: Any) -> str | float:
    """``ship.hull.frequency``: ``natural``, ``inf`` or a frequency > 0 [rad/s]."""
    if isinstance(value, str) and value in ("natural", "inf"):
        return value
    if isinstance(value, int | float) and not isinstance(value, bool) and value > 0:
        return float(value)
    raise ConfigError(
        "ship.hull.frequency", value, "expected natural, inf or a frequency > 0 [rad/s]"
    )


@contextlib.contextmanager
def _quiet(name: str) -> Iterator[None]:
    """The logger ``name`` at ERROR while reading a mesh (capytaine warns of warped panels)."""
    logger = logging.getLogger(name)
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


def _read_mesh(hull: dict[str, Any], fields_: dict[str, Any]) -> MeshHull:
    """The :class:`shipmodel.hydro.MeshHull` of ``ship.hull.mesh`` (a file capytaine reads; a
    relative path is taken from the current directory)."""
    text = str(hull["mesh"])
    path = Path(text).expanduser()
    if not path.is_file():
        raise ConfigError("ship.hull.mesh", text, "no such file (a relative path is taken from "
                          "the current directory)")  # fmt: skip
    cpt = capytaine()
    try:
        with _quiet("capytaine"):
            mesh = cpt.load_mesh(path)
    except Exception as err:  # the readers raise what they raise: one line naming the file
        reason = " ".join(str(err).split()) or type(err).__name__
        raise ConfigError("ship.hull.mesh", text, f"cannot read it as a mesh: {reason}") from None
    return mesh_hull(mesh, name=text, L=hull["L"], **fields_)


def build_hull(hull: dict[str, Any], units: str) -> Hull | MeshHull:
    """The hull of a ``ship.hull`` node (plain dict): a :class:`shipmodel.strip.Hull`, or for
    ``form: mesh`` the :class:`shipmodel.hydro.MeshHull` of the mesh file.

    Raises
    ------
    ConfigError
        An unknown form, a key the form needs left null, or one it does not take set; a mesh
        file that is missing or cannot be read.
    ParameterError
        A value the hull rejects (raised by ``shipmodel.strip.Hull`` or ``MeshHull``).
    BemUnavailable
        ``form: mesh`` without the optional extra ``bem``.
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
    if form == "mesh":
        return _read_mesh(hull, fields_)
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
    if err_key in _BEM_KEYS:
        return f"hull.bem.{err_key}"
    if err_key in ("mesh", "method"):
        return f"hull.{err_key}"
    if err_key == "LCB" or err_key in _HULL_COMMON or err_key in HULL_FORMS.get(form, ()):
        return f"hull.{err_key}"
    return "hull.form"  # a station the form generated (e.g. a section no Lewis form fits)


def _panel_code(hull: Hull | MeshHull, rule: str | float, opts: dict[str, Any],
                hydro: HydroRun) -> tuple[Any, dict[str, dict[str, Any]]]:  # fmt: skip
    """The panel code's coefficients of a hull, and what it solved (when recording)."""
    store = RecordingStore(hydro.store) if hydro.record else (hydro.store or MemoryStore())
    bem = coefficients(hull, rule, method="bem", store=store, mapper=hydro.mapper, **opts)
    return bem, (store.saved if isinstance(store, RecordingStore) else {})


def hull_point(raw: dict[str, Any], values: dict[str, float], sk: str,
               hydro: HydroRun | None = None) -> ShipPoint:  # fmt: skip
    """The ship of a hull: eq. (3) by strip theory, or the panel code
    (``ship.hull.method: bem``, run as ``hydro`` says), at the hull's frequency rule. A hull of
    stations solved by the panel code also gets strip theory's coefficients (``strip``), for
    the report's comparison."""
    hull_raw = raw["hull"]
    form = str(hull_raw.get("form"))
    method = str(hull_raw.get("method") or "strip")
    try:
        rule = _frequency_rule(hull_raw.get("frequency"))
    except ConfigError as err:
        raise ship_config_error("hull.frequency", err.value, err.allowed, values, sk) from None
    bem_raw = hull_raw.get("bem") or {}
    opts = {k: bem_raw[k] for k in _BEM_KEYS if bem_raw.get(k) is not None}
    try:
        hull = build_hull(hull_raw, str(raw["units"]))
        if isinstance(hull, MeshHull) and method == "strip":
            raise ConfigError("ship.hull.method", method, "a hull given by its mesh has no "
                              "sections for strip theory: set ship.hull.method=bem")  # fmt: skip
        if isinstance(hull, MeshHull):
            for k in ("panels", "panel_size"):
                if k in opts:
                    raise ConfigError(f"ship.hull.bem.{k}", opts[k], "a hull given by its "
                                      "mesh keeps the mesh's own panels")  # fmt: skip
        strip = None if isinstance(hull, MeshHull) else strip_coefficients(hull, frequency=rule)
        bem, solutions = None, {}
        if method == "bem":
            bem, solutions = _panel_code(hull, rule, opts, hydro or HydroRun())
    except BemUnavailable as err:
        raise ConfigError(f"ship.hull.{'form' if form == 'mesh' else 'method'}",
                          form if form == "mesh" else method, str(err)) from None  # fmt: skip
    except ParameterError as err:
        key = _hull_key(err.key, form)
        if key == "hull.form":
            raise ship_config_error(key, form, str(err), values, sk) from None
        raise ship_config_error(key, err.value, err.allowed, values, sk) from None
    except StripError as err:
        raise ship_config_error("hull.frequency", rule, str(err), values, sk) from None
    ship = bem.ship if bem is not None else strip.ship  # type: ignore[union-attr]
    return ShipPoint(ship, dict(values), hull, strip, copy.deepcopy(hull_raw), bem=bem,
                     solutions=solutions)  # fmt: skip


def hull_points_or_errors(
    jobs: list[tuple[dict[str, Any], dict[str, float], str, HydroRun | None]],
) -> list[ShipPoint | tuple[str, Any, str]]:
    """:func:`hull_point` of each ``(raw, values, sweep key, hydro)`` (in any process): the
    point, or the ConfigError's ``(key, value, allowed)`` (returned, not raised, so that it
    crosses a process boundary intact)."""
    out: list[ShipPoint | tuple[str, Any, str]] = []
    for raw, values, sk, hydro in jobs:
        try:
            out.append(hull_point(raw, values, sk, hydro))
        except ConfigError as err:
            out.append((err.key, err.value, err.allowed))
    return out


def keep_solutions(point: ShipPoint, store: DiskStore | None) -> ShipPoint:
    """Save what a worker's panel code solved for ``point`` into ``store`` (the parent's
    disk store; nothing without one), and the point without it."""
    if not point.solutions:
        return point
    if store is not None:
        for key, entry in point.solutions.items():
            store.save(key, entry)
    return replace(point, solutions={})
