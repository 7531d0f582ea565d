"""Checks of single config values and sweep axes, each failure a :class:`ConfigError` naming
the key and the value and saying what is allowed."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from omegaconf import DictConfig, ListConfig

from shipmodel import MODELS

from .errors import ConfigError

__all__ = ["axis", "axis_len", "finite", "model_list"]


def finite(key: str, value: Any, *, positive: bool = False) -> float:
    """``value`` as a float: a finite number (``> 0`` with ``positive``)."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(key, value, "expected a finite number")
    if positive and not value > 0:
        raise ConfigError(key, value, "expected a number > 0")
    return float(value)


def axis(key: str, value: Any) -> np.ndarray | None:
    """A numeric sweep axis: null, a non-empty list of finite numbers, or ``{start, stop, num}``
    with ``num >= 1`` and ``stop >= start`` (``num`` points, ``np.linspace``)."""
    if value is None:
        return None
    if isinstance(value, DictConfig | dict):
        spec = dict(value)
        if set(spec) != {"start", "stop", "num"}:
            raise ConfigError(key, value, "a range needs exactly the keys start, stop, num")
        start = finite(f"{key}.start", spec["start"])
        stop = finite(f"{key}.stop", spec["stop"])
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise ConfigError(f"{key}.num", num, "expected an integer >= 1")
        if stop < start:
            raise ConfigError(key, value, "expected stop >= start")
        if num == 1 and stop != start:
            raise ConfigError(f"{key}.num", num, "a range of one point needs start == stop")
        return np.linspace(start, stop, num)
    if isinstance(value, ListConfig | list | tuple):
        items = list(value)
        if not items:
            raise ConfigError(
                key, value, "an empty axis gives no cases: use null to keep the load's value"
            )
        return np.array([finite(key, v) for v in items])
    return np.array([finite(key, value)])


def axis_len(value: Any) -> int:
    """Points of a sweep axis, counted without building it (1 for null, or for a malformed
    axis, which :func:`axis` then reports)."""
    if isinstance(value, DictConfig | dict):
        num = value.get("num")
        return num if isinstance(num, int) and not isinstance(num, bool) and num > 1 else 1
    if isinstance(value, ListConfig | list | tuple):
        return max(len(value), 1)
    return 1


def model_list(key: str, value: Any) -> tuple[str, ...]:
    """A load model or a list of distinct ones, each of :data:`shipmodel.MODELS`."""
    items = list(value) if isinstance(value, ListConfig | list | tuple) else [value]
    if not items:
        raise ConfigError(key, value, f"expected one or more of {list(MODELS)}")
    for item in items:
        if item not in MODELS:
            raise ConfigError(key, item, f"expected one of {list(MODELS)}")
    if len(set(items)) != len(items):
        raise ConfigError(key, value, "a model is listed twice")
    return tuple(items)
