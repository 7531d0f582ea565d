"""``python -m pipeline.report [overrides]``."""

from .cli import main

main()
