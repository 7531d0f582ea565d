"""The configuration error and the exit codes of the two entry points (a leaf).

Exit codes of ``shipstudy-run`` (``pipeline.run``): 0 success; 1 a composition error Hydra
reports itself, or the results could not be written (a full disk: the previous results stay
intact); 2 invalid configuration (one line on stderr, nothing written); 3 the run completed
but some cases failed; 4 another run of the same ``name`` holds its folder; 5 the Dask
scheduler of ``runner.address`` could not be reached; 130 Ctrl-C (143 SIGTERM).
``shipstudy-report`` exits 0 or 2 (:mod:`pipeline.report.cli`).
"""

from __future__ import annotations

from omegaconf import DictConfig, ListConfig, OmegaConf

__all__ = [
    "ConfigError",
    "ship_config_error",
    "EXIT_WRITE",
    "EXIT_CONFIG",
    "EXIT_FAILED_CASES",
    "EXIT_BUSY",
    "EXIT_SCHEDULER",
]

#: The results could not be written (the previous ones are intact).
EXIT_WRITE = 1
#: Invalid configuration: one line on stderr, nothing written.
EXIT_CONFIG = 2
#: The run completed, but some cases failed.
EXIT_FAILED_CASES = 3
#: Another run holds the folder's lock: this one is refused.
EXIT_BUSY = 4
#: The Dask scheduler of ``runner.address`` could not be reached: nothing was solved.
EXIT_SCHEDULER = 5


class ConfigError(ValueError):
    """An invalid configuration value: one line naming the key, the value and what is allowed."""

    def __init__(self, key: str, value: object, allowed: str) -> None:
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"{key}={_show(value)}: {allowed}")


def _show(value: object) -> str:
    if isinstance(value, DictConfig | ListConfig):
        value = OmegaConf.to_container(value)
    return repr(value)


def ship_config_error(
    key: str, value: object, allowed: str, values: dict[str, float], sk: str
) -> ConfigError:
    """An error of the ship's ``key`` (as written under ``ship``, e.g. ``"A"``,
    ``"hull.draft"``) as a ConfigError naming the config key: the sweep key ``sk.ship.<key>``
    when the ship is a point of a ship sweep (``values``: its swept keys and values; the swept
    key itself if it is the offending one)."""
    if not values:
        return ConfigError(f"ship.{key}", value, allowed)
    if key in values:
        return ConfigError(f"{sk}.ship.{key}", values[key], allowed)
    (first, v), *rest = values.items()
    others = "".join(f", {sk}.ship.{k}={x!r}" for k, x in rest)
    return ConfigError(f"{sk}.ship.{first}", v, f"gives ship.{key}={value!r}{others}: {allowed}")
