"""setuptools shim: every metadata field lives in pyproject.toml.

Only the package list is computed here, because pyproject.toml cannot combine automatic
discovery (``shipmodel*``, ``pipeline*``) with a package whose folder has another name: the
checkout's top-level ``conf/`` is installed as the package ``shipstudy_conf`` (Hydra finds it
as ``pkg://shipstudy_conf``); its YAML files are package data (pyproject.toml's globs).
"""

from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["shipmodel", "shipmodel.*", "pipeline", "pipeline.*"])
    + ["shipstudy_conf"],
    package_dir={"shipstudy_conf": "conf"},
)
