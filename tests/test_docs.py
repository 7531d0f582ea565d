"""The README documents every output column with its unit, and shows the two set-up commands."""

from __future__ import annotations

import re

from pipeline.config import PROJECT_ROOT
from pipeline.tables import summary_schema, timeseries_schema

README = (PROJECT_ROOT / "README.md").read_text()


def test_setup_section_has_exactly_the_two_commands():
    setup = README.split("## Set up", 1)[1].split("```", 2)[1]
    commands = [line.split("#")[0].strip() for line in setup.splitlines()[1:] if line.strip()]
    assert commands == ["make study", "make test"]


def test_every_column_is_documented_with_its_unit():
    for schema in (summary_schema("US"), timeseries_schema("US")):
        for field in schema:
            unit = field.metadata[b"unit"].decode()
            row = re.search(rf"^\| `{re.escape(field.name)}` \| ([^|]+) \|", README, re.M)
            assert row, f"README lacks the column {field.name}"
            assert row.group(1).strip().startswith(unit), field.name
