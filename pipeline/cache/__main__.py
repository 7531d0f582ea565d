"""``python -m pipeline.cache``: the ``shipstudy-cache`` command (:mod:`pipeline.cache.cli`)."""

from .cli import main

main()
