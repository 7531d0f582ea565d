"""The one composition of the config tree, and composition errors in one line.

:func:`compose` composes the tree with Hydra's compose API as the command line would, without
running anything; the run stage, the report stage, the tests and the benchmarks all compose
through it (:func:`pipeline.naming.compose_named` adds the study's name).

Hydra reports a composition error (a misspelt key, a value of the wrong type or outside an
enumeration, an unknown option) on several lines with exit 1. :func:`check_command_line`
composes the command line's overrides first, with the same search path, and turns such an
error into the project's one line, ``shipstudy: invalid configuration: <key>=<value>: <what
is allowed>``, exit 2, before anything is written. A key added with ``+`` that the schema
does not know fails the same way. Solver-free: the report stage uses it too.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hydra import compose as hydra_compose
from hydra import initialize_config_dir, initialize_config_module
from hydra.errors import HydraException, MissingConfigException
from hydra.main import get_args_parser
from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import ConfigAttributeError, ConfigKeyError, OmegaConfBaseException

from . import schema
from .errors import EXIT_CONFIG
from .layout import CONFIG_MODULE, CONFIG_PATH

__all__ = [
    "Composed",
    "check_command_line",
    "compose",
    "compose_checked",
    "compose_with_choices",
    "composition_error",
    "composition_problem",
    "initialize",
]


def initialize() -> Any:
    """Hydra's compose-API context over the installed config tree (``pkg://shipstudy_conf``;
    ``conf/`` itself in a checkout that was never installed)."""
    if CONFIG_PATH.startswith("pkg://"):
        return initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3")
    return initialize_config_dir(config_dir=CONFIG_PATH, version_base="1.3")


@dataclasses.dataclass(frozen=True)
class Composed:
    """A composed config tree (without Hydra's own node) and the group options it was
    composed from (``hydra.runtime.choices``: group -> option)."""

    cfg: DictConfig
    choices: dict[str, Any]


def compose_with_choices(
    overrides: Sequence[str] = (),
    config_dir: str | Path | None = None,
    config_name: str = "config",
) -> Composed:
    """The config tree composed with Hydra's compose API, as the command line would, without
    running anything: the installed tree (``pkg://shipstudy_conf``, the checkout's ``conf/``),
    with ``config_dir`` (the command line's ``--config-dir``) searched first when given; and
    the group options chosen.

    Raises
    ------
    hydra.errors.HydraException, omegaconf.errors.OmegaConfBaseException
        Hydra's composition errors (:func:`composition_error` gives their one line).
    """
    overrides = list(overrides)
    if config_dir is not None:
        where = Path(config_dir).expanduser().resolve()
        overrides.append(f"hydra.searchpath=[file://{where}]")
    with initialize():
        cfg = hydra_compose(config_name=config_name, overrides=overrides, return_hydra_config=True)
    choices = dict(cfg.hydra.runtime.choices)
    with open_dict(cfg):
        del cfg["hydra"]
    return Composed(cfg, choices)


def compose(
    overrides: Sequence[str] = (),
    config_dir: str | Path | None = None,
    config_name: str = "config",
) -> DictConfig:
    """The tree of :func:`compose_with_choices` (``name`` as composed: null unless set)."""
    return compose_with_choices(overrides, config_dir, config_name).cfg


def _override_text(overrides: Sequence[str], full_key: str | None) -> str | None:
    """The command-line override that sets ``full_key`` (``key=value``, without ``+``/``~``)."""
    if not full_key:
        return None
    dotted = full_key.replace("[", ".").replace("]", "")
    for text in overrides:
        key = text.split("=", 1)[0].lstrip("+~")
        if key in (full_key, dotted):
            return text.lstrip("+~")
    return None


def composition_error(err: Exception, overrides: Sequence[str] = ()) -> str:
    """One line for a composition error: the override (or key) it concerns and what is
    allowed there."""
    if isinstance(err, MissingConfigException):
        group = (err.missing_cfg_file or "").split("/")[0]
        options = ", ".join(err.options or ())
        text = _override_text(overrides, group) or err.missing_cfg_file or str(err)
        if options:
            return f"{text}: no such option of {group}; expected one of {options}"
        return f"{text}: {str(err).splitlines()[0]}"
    cause = err if isinstance(err, OmegaConfBaseException) else err.__cause__
    if isinstance(cause, OmegaConfBaseException) and cause.full_key:
        text = _override_text(overrides, cause.full_key) or cause.full_key
        if isinstance(cause, ConfigAttributeError | ConfigKeyError) and dataclasses.is_dataclass(
            cause.object_type
        ):
            allowed = ", ".join(f.name for f in dataclasses.fields(cause.object_type))
            return f"{text}: not a key of the schema; expected one of {allowed}"
        reason = (cause.msg or str(cause)).splitlines()[0]
        return f"{text}: {reason}"
    lines = [ln.strip() for ln in str(err).splitlines() if ln.strip()]
    if cause is not None:
        lines += [ln.strip() for ln in str(cause).splitlines()[:1] if ln.strip()]
    return ": ".join(lines[:2]) or type(err).__name__


def compose_checked(
    overrides: Sequence[str],
    config_dir: str | Path | None = None,
    config_name: str = "config",
) -> Composed | str:
    """:func:`compose_with_choices`, or what is wrong with composing ``overrides`` (Hydra's
    error, or a key the schema does not know) as one line."""
    overrides = list(overrides)
    try:
        composed = compose_with_choices(overrides, config_dir, config_name)
    except (HydraException, OmegaConfBaseException) as err:
        return composition_error(err, overrides)
    except AssertionError:  # OmegaConf refuses a key under a null node (ship.hull.beam=3)
        return _under_null(overrides, config_dir, config_name)
    extra = schema.unknown_key(composed.cfg)
    if extra is not None:
        key, value, allowed = extra
        return f"{key}={value!r}: not a key of the schema; expected one of {allowed}"
    return composed


def composition_problem(
    overrides: Sequence[str],
    config_dir: str | Path | None = None,
    config_name: str = "config",
) -> str | None:
    """What is wrong with composing ``overrides`` (:func:`compose_checked`), or None."""
    found = compose_checked(overrides, config_dir, config_name)
    return found if isinstance(found, str) else None


#: What to say of a key under a node that is null in the composed config, per node.
_NULL_NODES = {
    "ship.hull": "the ship is given by its coefficients, not by a hull (choose a ship option "
    "with a hull, e.g. ship=table1_hull)",
}


def _under_null(overrides: Sequence[str], config_dir: str | Path | None, config_name: str) -> str:
    """The line for an override whose key lies under a node that is null once the other
    overrides are applied (``ship.hull.beam=3`` on a ship given by its coefficients, where
    ``ship.hull`` is null): found by composing without the dotted overrides and walking each
    one's parents."""
    dotted = [o for o in overrides if "=" in o and "." in o.split("=", 1)[0]]
    try:
        cfg = compose([o for o in overrides if o not in dotted], config_dir, config_name)
    except (HydraException, OmegaConfBaseException, AssertionError):
        cfg = None
    for text in dotted:
        key = text.split("=", 1)[0].lstrip("+~")
        parts = key.split(".")
        for i in range(1, len(parts)):
            parent = ".".join(parts[:i])
            if cfg is not None and OmegaConf.select(cfg, parent, default="?") is None:
                why = _NULL_NODES.get(parent, f"{parent} is null, so it has no key {parts[i]}")
                return f"{text.lstrip('+~')}: {why}"
    return f"{' '.join(overrides)}: a key under a null node of the config"


def check_command_line(argv: Sequence[str] | None = None) -> None:
    """Compose the command line's overrides as Hydra will, and exit 2 with one line if the
    composition fails or adds a key the schema does not know. Skipped (Hydra handles it) for
    ``--help``, ``--hydra-help``, ``--cfg``, ``--info``, ``--shell-completion``, ``-m`` and
    ``--config-path``."""
    args = get_args_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    if (
        args.help
        or args.hydra_help
        or args.cfg
        or args.info
        or args.shell_completion
        or args.multirun
        or args.experimental_rerun
        or args.config_path
    ):
        return
    line = composition_problem(args.overrides, args.config_dir, args.config_name or "config")
    if line is not None:
        print(f"shipstudy: invalid configuration: {line}", file=sys.stderr)
        sys.exit(EXIT_CONFIG)
