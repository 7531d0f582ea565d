"""setuptools shim: every metadata field lives in pyproject.toml.

Only the package list is computed here, because pyproject.toml cannot combine automatic
discovery (``shipmodel*``, ``pipeline*``) with a package whose folder has another name: the
checkout's top-level ``conf/`` is installed as the package ``shipstudy_conf`` (Hydra finds it
as ``pkg://shipstudy_conf``), each of its group folders as a subpackage found by discovery, so
a new group or a new YAML file ships without being listed; the YAML files are package data.
"""

from setuptools import find_namespace_packages, find_packages, setup

CONF = ["shipstudy_conf"] + [
    f"shipstudy_conf.{name}"
    for name in find_namespace_packages(where="conf", exclude=["__pycache__", "*.__pycache__"])
]

setup(
    packages=find_packages(include=["shipmodel", "shipmodel.*", "pipeline", "pipeline.*"]) + CONF,
    package_dir={"shipstudy_conf": "conf"},
    package_data={name: ["*.yaml"] for name in CONF},
)
