"""The README documents every output column with its unit, and shows the two set-up commands."""

from __future__ import annotations

import re

from pipeline.config import PROJECT_ROOT
from pipeline.tables import load_series_schema, loads_schema, summary_schema, timeseries_schema

README = (PROJECT_ROOT / "README.md").read_text()


def test_setup_section_has_exactly_the_two_commands():
    setup = README.split("## Set up", 1)[1].split("```", 2)[1]
    commands = [line.split("#")[0].strip() for line in setup.splitlines()[1:] if line.strip()]
    assert commands == ["make study", "make test"]


def test_every_column_is_documented_with_its_unit():
    files = {
        "summary.parquet": summary_schema,
        "timeseries.parquet": timeseries_schema,
        "loads.parquet": loads_schema,
        "load_timeseries.parquet": load_series_schema,
    }
    for name, make in files.items():
        schema = make("US")
        # the table under the file's name in "Output columns"
        table = README.split(f"\n`{name}`\n\n", 1)[1].split("\n\n", 1)[0]
        for field in schema:
            unit = field.metadata[b"unit"].decode()
            row = re.search(rf"^\| `{re.escape(field.name)}` \| ([^|]+) \|", table, re.M)
            assert row, f"README lacks the column {field.name} of {make.__name__}"
            assert row.group(1).strip().startswith(unit), field.name


def test_the_physics_core_example_runs():
    """The README's shipmodel example, executed as written."""
    code = README.split("## The physics core", 1)[1].split("```python", 1)[1].split("```", 1)[0]
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - our own README
    res = namespace["res"]
    assert res.load_metrics["departure"].tolist() == [[0, 1]]  # bow, stern
    assert res.load_series["P"].shape == (1, 2, 3)
