"""``ship.hull.method=bem`` without the optional extra: one line naming it (no Capytaine
needed, so this runs where the panel code's own tests are skipped)."""

from __future__ import annotations

import sys

from tests.pipeline.conftest import config_error

BEM = ["ship=table1_hull", "ship.hull.method=bem", "ship.hull.bem.panels=100"]
SMALL = ["sweep.v0_norm={start:0.2,stop:2.0,num:4}", "runner.progress=false"]


def test_without_the_extra_the_config_is_one_line_naming_it(monkeypatch, tmp_path):
    # Oracle: the import machinery (a None entry in sys.modules makes the import fail). The
    # command line turns this line into exit 2 as every ConfigError (test_config.py).
    monkeypatch.setitem(sys.modules, "capytaine", None)
    line = config_error([f"results_dir={tmp_path}", *BEM, *SMALL])
    assert line.startswith("ship.hull.method='bem': ") and "\n" not in line
    assert "optional extra 'bem'" in line and "pip install 'shipstudy[bem]'" in line
