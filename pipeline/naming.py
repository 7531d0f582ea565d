"""A study's name and folder, from the composed config alone (no physics, no solver).

Shared by the run stage and the report stage, so that both derive the same folder from the
same overrides and :mod:`pipeline.report` needs nothing of ``shipmodel`` to find its input.

The folder's default name identifies the configuration: the study's name (or
``<load.label>-<sweep.label>``) alone when the result-relevant config is the one its
``study``, ``load`` and ``sweep`` options compose to with every other default; else that
name, ``-`` and the first 8 hex digits of the BLAKE2b digest of the result-relevant config
(:func:`config_digest`). Result-relevant: everything but ``name``, ``results_dir``,
``runner``, ``report`` and ``hydra`` (and, with a study, the top-level ``load``, ``sweep``
and ``timeseries`` that the study replaces). A job of a Hydra multirun lands in
``<name>/<its overrides>`` (:func:`job_subdir`), ``<name>`` defaulting to
``<base>-multirun``.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.resources
import json
import shlex
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from hydra import compose as hydra_compose
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from .compose import compose, compose_with_choices
from .layout import CONFIG_MODULE, CONFIG_PATH, base_dir

__all__ = [
    "GROUPS",
    "NOT_RESULTS",
    "compose_named",
    "config_digest",
    "job_subdir",
    "rerun_hint",
    "resolve_name",
    "result_config",
    "results_dir",
    "study_name",
]

#: The config groups whose options the base name already says (any other group's option,
#: ``ship=...`` or ``solver=...``, adds the digest like a value override).
GROUPS = ("study", "load", "sweep")
#: Top-level keys that never change a result: they do not enter the folder's name.
NOT_RESULTS = ("name", "results_dir", "runner", "report", "hydra")


def result_config(cfg: DictConfig) -> dict[str, Any]:
    """The resolved config less the keys that cannot change a result (:data:`NOT_RESULTS`;
    with a study, also the top-level ``load``, ``sweep`` and ``timeseries`` it replaces)."""
    tree = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(tree, dict)
    drop = set(NOT_RESULTS)
    if tree.get("study") is not None:
        drop |= {"load", "sweep", "timeseries"}
    return {k: v for k, v in tree.items() if k not in drop}


def _json_tree(cfg: DictConfig) -> dict[str, Any]:
    """:func:`result_config` through canonical JSON, as :func:`_reference` returns it."""
    return json.loads(json.dumps(result_config(cfg), sort_keys=True, default=str))


def config_digest(cfg: DictConfig) -> str:
    """BLAKE2b (8 bytes, hex) of the canonical JSON of :func:`result_config`."""
    text = json.dumps(result_config(cfg), sort_keys=True, default=str)
    return hashlib.blake2b(text.encode(), digest_size=8).hexdigest()


def _base(cfg: DictConfig) -> str:
    if cfg.study is not None:
        return str(cfg.study.name)
    return f"{cfg.load.label}-{cfg.sweep.label}"


def _hydra_choices() -> Mapping[str, Any] | None:
    """The group options of the running Hydra job, or None outside ``@hydra.main``."""
    if not HydraConfig.initialized():
        return None
    return dict(HydraConfig.get().runtime.choices)


def _multirun() -> bool:
    return HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN


def _tree_stamp() -> tuple[tuple[str, int, int], ...]:
    """Every YAML file of the installed config tree with its modification time and size: what
    a composition through the compose API reads (besides the schema, which is code)."""
    if CONFIG_PATH.startswith("pkg://"):
        root = Path(str(importlib.resources.files(CONFIG_MODULE)))
    else:
        root = Path(CONFIG_PATH)
    return tuple(
        (str(p.relative_to(root)), st.st_mtime_ns, st.st_size)
        for p in sorted(root.rglob("*.yaml"))
        for st in [p.stat()]
    )


@functools.lru_cache(maxsize=64)
def _tree_reference(overrides: tuple[str, ...], stamp: tuple) -> str:
    """:func:`result_config` of the installed tree composed with ``overrides``, as canonical
    JSON; memoised by the tree's file stamps (``stamp``), so that an edited file is read
    again."""
    return json.dumps(_json_tree(compose(list(overrides))), sort_keys=True)


def _reference(choices: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`_json_tree` of the config the study, load and sweep options alone compose to
    (within a running Hydra app, over its search path; else the installed tree's, the same
    options composing to the same config until a file of the tree changes)."""
    overrides = [f"{g}={choices[g]}" for g in GROUPS if choices.get(g) is not None]
    if GlobalHydra.instance().is_initialized():
        if HydraConfig.initialized() and HydraConfig.get().searchpath:
            # a user's folder given as hydra.searchpath (--config-dir is in the global one)
            paths = ",".join(f"'{p}'" for p in HydraConfig.get().searchpath)
            overrides.append(f"hydra.searchpath=[{paths}]")
        return _json_tree(hydra_compose(config_name="config", overrides=overrides))
    return json.loads(_tree_reference(tuple(overrides), _tree_stamp()))


def study_name(
    cfg: DictConfig, choices: Mapping[str, Any] | None = None, multirun: bool | None = None
) -> str:
    """``name``, or else the name that identifies the configuration (the module's docstring).

    Parameters
    ----------
    cfg : the composed config
    choices : the group options it was composed from (``hydra.runtime.choices``); by default
        those of the running Hydra job. Without them the digest is always appended.
    multirun : a job of a Hydra multirun (its subfolder names its overrides, so the name is
        ``<base>-multirun``); by default, whether the running Hydra job is one
    """
    if cfg.name is not None:
        return str(cfg.name)
    base = _base(cfg)
    if _multirun() if multirun is None else multirun:
        return f"{base}-multirun"  # each job's subfolder (job_subdir) names its overrides
    choices = _hydra_choices() if choices is None else choices
    if choices is not None and _reference(choices) == _json_tree(cfg):
        return base
    return f"{base}-{config_digest(cfg)[:8]}"


def resolve_name(
    cfg: DictConfig, choices: Mapping[str, Any] | None = None, multirun: bool | None = None
) -> DictConfig:
    """Set ``cfg.name`` to :func:`study_name` (so that the resolved config records it)."""
    if cfg.name is None:
        cfg.name = study_name(cfg, choices, multirun)
    return cfg


def compose_named(
    overrides: Sequence[str] = (), config_dir: str | Path | None = None
) -> DictConfig:
    """The config tree composed as the command line would (:func:`pipeline.compose.compose`),
    with ``name`` resolved as the command line resolves it (:func:`study_name`)."""
    composed = compose_with_choices(overrides, config_dir)
    return resolve_name(composed.cfg, composed.choices, multirun=False)


def job_subdir() -> str:
    """A multirun job's subfolder, named by its overrides (``hydra.job.override_dirname``,
    less the run-wide keys of ``config.yaml``); "" outside a multirun."""
    if not _multirun():
        return ""
    hc = HydraConfig.get()
    name = hc.job.override_dirname or f"job{hc.job.num}"
    return name.replace("/", "_")


def results_dir(cfg: DictConfig, project_root: Path | None = None) -> Path:
    """``results_dir``, absolute, or relative to ``project_root`` (default
    :func:`pipeline.layout.base_dir`)."""
    path = Path(str(cfg.results_dir)).expanduser()
    if path.is_absolute():
        return path
    return (base_dir() if project_root is None else project_root) / path


def rerun_hint() -> str:
    """How to regenerate a study's files: the run command with the overrides of this
    command line (Hydra's task overrides, when Hydra is running)."""
    overrides: list[str] = []
    if HydraConfig.initialized():
        overrides = list(HydraConfig.get().overrides.task)
    args = " ".join(shlex.quote(o) for o in overrides)
    return f"regenerate it with: python -m pipeline.run {args}".rstrip()
