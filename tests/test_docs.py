"""The README documents every output column with its unit, and shows the two set-up commands."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

from pipeline.config import PROJECT_ROOT
from pipeline.tables import (
    hull_coefficients_schema,
    hull_frequencies_schema,
    hull_sections_schema,
    load_series_schema,
    loads_schema,
    radiation_curves_schema,
    radiation_models_schema,
    summary_schema,
    timeseries_schema,
)
from tests.pipeline.conftest import cli, spec_for

README = (PROJECT_ROOT / "README.md").read_text()


def test_setup_section_has_exactly_the_two_commands():
    setup = README.split("## Set up", 1)[1].split("```", 2)[1]
    commands = [line.split("#")[0].strip() for line in setup.splitlines()[1:] if line.strip()]
    assert commands == ["make study", "make test"]


def test_every_column_is_documented_with_its_unit():
    def summary_with_hull(units: str):
        return summary_schema(units, hull=True, radiation=True)

    files = {
        "summary.parquet": summary_with_hull,  # with a ship from its hull's, and Cummins'
        "radiation_models.parquet": radiation_models_schema,
        "radiation_curves.parquet": radiation_curves_schema,
        "timeseries.parquet": timeseries_schema,
        "loads.parquet": loads_schema,
        "load_timeseries.parquet": load_series_schema,
        "hull_sections.parquet": hull_sections_schema,
        "hull_frequencies.parquet": hull_frequencies_schema,
        "hull_coefficients.parquet": hull_coefficients_schema,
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


# --------------------------------------------------------------------------------------------
# Nothing the project ships points outside the repository; its Markdown links resolve.

ROOT = PROJECT_ROOT.resolve()
#: Names of places that exist only beside the checkout the project was developed in.
OUTSIDE = ("physics.md", "../shared", "shared/seed", "/work/")
#: Absolute filesystem paths (a URL's "//host/" is not one: the look-behind skips it).
ABSOLUTE = re.compile(r"(?<![\w.:/~-])/(?:work|home|tmp|Users|mnt|root|opt|srv|var|private)/")
#: A path that climbs out of its file's folder, e.g. ``../README.md#units``.
UPWARD = re.compile(r"(?:\.\./)+[\w./#-]*")
#: Inline Markdown links ``[text](target "title")`` and reference definitions ``[x]: target``.
LINK = re.compile(
    r"\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)|^\s*\[[^\]]+\]:\s*(\S+)", re.M
)


#: Folders that hold no shipped source: environments, build outputs, caches, results.
_NOT_SHIPPED = {".venv", "venv", ".git", "build", "dist", "results", "__pycache__", "node_modules"}


def _repository_files(suffixes: tuple[str, ...], names: tuple[str, ...] = ()) -> list[Path]:
    """The repository's own files with these suffixes or names, outside generated folders,
    hidden folders (but ``.ci``) and ``*.egg-info``."""
    out = []
    for path in sorted(ROOT.rglob("*")):
        parts = path.relative_to(ROOT).parts[:-1]
        if any(
            p in _NOT_SHIPPED or p.endswith(".egg-info") or (p.startswith(".") and p != ".ci")
            for p in parts
        ):
            continue
        if path.is_file() and (path.suffix in suffixes or path.name in names):
            out.append(path)
    return out


def _markdown_files() -> list[Path]:
    """README.md, docs/ and every other Markdown file of the repository, results/README.md
    included (the one file of results/ that is committed)."""
    readme = ROOT / "results" / "README.md"
    return _repository_files((".md",)) + ([readme] if readme.is_file() else [])


def _shipped_files() -> list[Path]:
    """The package, the pipeline, the configs, the benchmarks, CI and the build files: every
    source or config file outside ``tests/``."""
    files = _repository_files(
        (".py", ".yaml", ".yml", ".toml", ".cfg", ".sh"), ("Makefile", "MANIFEST.in")
    )
    return [p for p in files if p.relative_to(ROOT).parts[0] != "tests"]


def _test_files() -> list[Path]:
    return [p for p in sorted((ROOT / "tests").rglob("*.py")) if p.name != "test_docs.py"]


def _inside(path: Path) -> bool:
    try:
        path.resolve().relative_to(ROOT)
    except ValueError:
        return False
    return True


def github_slug(heading: str) -> str:
    """The anchor GitHub gives a heading: inline code and link markup dropped, lower case,
    punctuation other than ``-`` and ``_`` removed, each space a hyphen."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading).replace("`", "")
    text = re.sub(r"[^\w\- ]", "", text.strip().lower())
    return text.replace(" ", "-")


def anchors(markdown: str) -> set[str]:
    """Every heading anchor of a Markdown text (headings inside code fences are none), with
    GitHub's ``-1``, ``-2`` suffixes for repeated headings."""
    seen: dict[str, int] = {}
    out = set()
    fenced = False
    for line in markdown.splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if fenced or not m:
            continue
        slug = github_slug(m.group(1))
        n = seen.get(slug, 0)
        out.add(slug if n == 0 else f"{slug}-{n}")
        seen[slug] = n + 1
    return out


def test_github_slug_follows_githubs_rule():
    """Anchors worked out by hand with GitHub's rule (github-slugger: lower case, punctuation
    dropped, spaces to hyphens, repeats numbered), and a heading in a code fence is none."""
    assert github_slug("Coefficients from the hull (eq. 3)") == "coefficients-from-the-hull-eq-3"
    assert github_slug("Initial state: static equilibrium") == "initial-state-static-equilibrium"
    assert github_slug("The paper study (`study=paper`)") == "the-paper-study-studypaper"
    assert anchors("# A\n## A\n```\n# B\n```\n") == {"a", "a-1"}


def outside_references(path: Path, text: str) -> list[str]:
    """What in ``text`` (the contents of ``path``) names a place outside the repository: the
    development machine's sibling folders, an absolute path, or a ``../`` path that leaves the
    checkout or names nothing in it."""
    found = [f"mentions {name!r}" for name in OUTSIDE if name in text]
    found += [f"absolute path {m.group(0)!r}" for m in ABSOLUTE.finditer(text)]
    for m in UPWARD.finditer(text):
        resolved = path.parent / m.group(0).split("#", 1)[0]
        if not (_inside(resolved) and resolved.exists()):
            found.append(f"{m.group(0)!r} leaves the repository or is missing")
    return found


def broken_links(path: Path, text: str) -> list[str]:
    """The Markdown links of ``text`` (the contents of ``path``) that do not resolve: a
    relative target that is no file of the repository, an absolute one, or an anchor that is
    no heading of its target. URLs (``https:``, ``mailto:``) are not checked."""
    found = []
    for m in LINK.finditer(text):
        target = m.group(1) or m.group(2)
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):
            continue
        file_part, _, anchor = target.partition("#")
        dest = (path.parent / file_part) if file_part else path
        if file_part.startswith("/"):
            found.append(f"{target!r} is absolute")
        elif not (_inside(dest) and dest.exists()):
            found.append(f"{target!r} does not resolve inside the repository")
        elif anchor and dest.suffix == ".md":
            headings = anchors(text if dest == path else dest.read_text(encoding="utf-8"))
            if anchor not in headings:
                found.append(f"{target!r}: no such heading")
    return found


def test_the_checks_find_what_they_look_for():
    """Each kind of fault, planted in a text, is reported; the same text without it is clean."""
    here = ROOT / "README.md"
    bad = (
        "see ../shared/physics.md and /work/shared/seed/ or /home/me/x, and ../../elsewhere\n"
        "[a](docs/nowhere.md) [b](docs/model.md#no-such-heading) [c](/etc/passwd) [d](#top)\n"
    )
    faults = outside_references(here, bad)
    assert any("physics.md" in f for f in faults)
    assert any("absolute path '/home/" in f for f in faults)
    assert any("'../../elsewhere'" in f for f in faults)
    links = broken_links(here, bad)
    assert len(links) == 4, links
    good = "# Top\n[ok](docs/model.md#equations-of-motion) [web](https://hydra.cc/) [t](#top)\n"
    assert outside_references(here, good) == [] and broken_links(here, good) == []


@pytest.mark.parametrize(
    "path", _markdown_files() + _shipped_files(), ids=lambda p: str(p.relative_to(ROOT))
)
def test_no_path_outside_the_repository(path: Path):
    """README, docs, results/README.md, code and configs name no place outside the checkout."""
    assert outside_references(path, path.read_text(encoding="utf-8", errors="replace")) == []


@pytest.mark.parametrize("path", _test_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_tests_cite_no_document_outside_the_repository(path: Path):
    """Tests may use absolute or upward paths as inputs, but cite only what the project has."""
    text = path.read_text(encoding="utf-8")
    assert [name for name in OUTSIDE if name in text] == []


@pytest.mark.parametrize("path", _markdown_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_markdown_link_resolves(path: Path):
    """Every relative link of the README and the docs names a file of the repository, and an
    anchor names a heading of its target."""
    assert broken_links(path, path.read_text(encoding="utf-8")) == []


def test_the_readme_links_to_the_model_documentation():
    assert "](docs/model.md" in README
    model = (ROOT / "docs" / "model.md").read_text(encoding="utf-8")
    for heading in (
        "equations-of-motion",
        "initial-state-static-equilibrium",
        "corrections-to-the-paper",
        "metrics-and-windows",
        "several-loads-beyond-the-paper",
        "numerical-methods",
        "coefficients-from-the-hull-eq-3",
    ):
        assert heading in anchors(model), heading


# --------------------------------------------------------------------------------------------
# "Reading the results", run as written against small real runs


def _section_blocks(title: str) -> list[str]:
    section = README.split(f"\n## {title}\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, re.S)


@pytest.fixture(scope="module")
def small_results(tmp_path_factory) -> Path:
    """``results/paper`` (the paper study, few speeds, a small map; run in process, the
    command line's own path) and ``results/damping`` (the README's multirun, two jobs of five
    speeds, by the command line's ``main()`` in this process,
    :func:`tests.pipeline.conftest.cli`: Hydra's multirun writes the job folders as a user's
    does; the multirun's command line in a process of its own:
    tests/pipeline/test_results_folders.py)."""
    from pipeline.run import execute

    work = tmp_path_factory.mktemp("reading")
    results = work / "results"
    few = "{start:0.2,stop:2.0,num:5}"
    paper = spec_for(
        [
            f"results_dir={results}",
            "runner.n_jobs=1",
            "study=paper",
            "name=paper",
            f"study.experiments.speed_sweep.sweep.v0_norm={few}",
            f"study.experiments.mass_ratio_sweep.sweep.v0_norm={few}",
            "study.experiments.speed_mass_ratio_map.sweep.v0_norm.num=4",
            "study.experiments.speed_mass_ratio_map.sweep.mass_ratio.num=2",
            "solver.tau_num=21",
        ]
    )
    assert execute(paper) == 0
    args = ["name=damping", "ship.b=80,130", "sweep=speed", f"sweep.v0_norm={few}"]
    proc = cli(["-m", f"results_dir={results}", "runner.n_jobs=1", *args])
    assert proc.returncode == 0, proc.stderr
    return work


@pytest.mark.slow
def test_reading_the_results_runs_as_written(small_results, monkeypatch, capsys):
    """The section's pandas and pyarrow code on real files: the merge adds the summary's
    columns without ``_x``/``_y`` duplicates and keeps every sample, the multirun reads as one
    table of both jobs, and the several-loads example names the departures it describes."""
    blocks = _section_blocks("Reading the results")
    assert len(blocks) == 3, "pandas/pyarrow, duckdb, Python API"
    monkeypatch.chdir(small_results)
    ns: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), ns)  # noqa: S102 - our own README
    series, one = ns["series"], ns["one"]
    assert not [c for c in one.columns if c.endswith(("_x", "_y"))], list(one.columns)
    assert {"model", "mass_ratio", "experiment"} <= set(one.columns)
    assert len(one) == len(series)  # every sample found its case, none duplicated
    assert set(one["experiment"]) == {"time_histories", "contact_force_histories"}
    assert set(ns["fig5"]["model"]) == {"mass", "force"} and len(ns["fig8"]) == 5
    printed = capsys.readouterr().out
    assert "b'unit': b'ft'" in printed and "b'US'" in printed  # z_st's metadata, the units
    table = ns["table"]
    # 2 jobs x 2 models (the default load case runs mass and force) x 5 speeds
    assert table.num_rows == 20 and sorted(set(table.column("b").to_pylist())) == [80.0, 130.0]

    if importlib.util.find_spec("duckdb") is not None:  # optional, as the README says
        exec(compile(blocks[1], "README.md", "exec"), {})  # noqa: S102

    api: dict = {}
    exec(compile(blocks[2], "README.md", "exec"), api)  # noqa: S102
    assert api["departures"] == [["bow", "stern", "stays"], ["separated"]]


# --------------------------------------------------------------------------------------------
# The numbers docs/model.md quotes for the case study are the model's


def test_the_case_study_numbers_of_the_model_documentation():
    """Each value quoted in docs/model.md, recomputed: the closed forms of eqs. (20)-(21) from
    eq. (22)'s coefficients by hand (and with the paper's misprinted ``A``), the envelope at the
    bow, the bare hull's periods, and heavy_fast's loss of contact from the solver."""
    import numpy as np

    from shipmodel import CaseArrays, MovingLoad, natural_frequencies, paper_ship, solve_batch

    doc = (ROOT / "docs" / "model.md").read_text(encoding="utf-8")
    c, g, A, C, G, a = 2588.5, -1242.5, 3148.7, 48306.24, -1242.5, 164.4  # eq. (22)
    L, Lg, g0, w = 19.2, 9.6, 32.2, 10.0 * 32.2  # eq. (23): m g0 of the 10 slug load
    det = c * C - g * G
    z_st, th_st = w * (C + g * Lg) / det, w * (G + c * Lg) / det
    z_bow, th_bow = w * (C + g * (Lg - L)) / det, w * (G + c * (Lg - L)) / det
    det_a = c * A - G * g  # the paper's eq. (21) as printed, with A
    z_a, th_a = w * (g * Lg + A) / det_a, w * (G + c * Lg) / det_a
    periods = 2 * np.pi / np.array(natural_frequencies(paper_ship()))
    ship = paper_ship()
    fast = MovingLoad("mass", 0.3 * ship.a, 0.0, 3.0 * np.sqrt(L * g0))
    tau_sep = solve_batch(CaseArrays.from_cases(ship, [fast])).metrics["tau_sep"][0]
    quoted = {
        "z_st = 0.09485 ft": z_st,
        "theta_st = 0.06155 rad": th_st,
        "z_st = -0.428 ft": z_a,
        "theta_st = 1.15 rad": th_a,
        "1.656 and 1.105": (z_bow / z_st, abs(th_bow / th_st)),
        "(0.905 for the case study)": th_st / abs(th_bow),
        "the periods are\n  1.674 s and 1.526 s": periods,
        "the window is 5.02 s": 3 * periods[0],
        "`tau = 0.487`": tau_sep,
        "(24.86 ft/s for the case study)": np.sqrt(L * g0),
        "`10 / 164.4 = 0.061`": 10 / a,
        "88.1 slug": 2837.76 / g0,
        "74.6 ft/s": 3.0 * np.sqrt(L * g0),
    }
    for text, value in quoted.items():
        assert text in doc, text
        values = np.atleast_1d(value)
        shown = [float(x) for x in re.findall(r"-?\d+\.\d+", text)][-values.size :]
        # each quoted figure (the last ones of the text) is the value rounded to its digits
        for s, v in zip(shown, values, strict=True):
            digits = len(f"{s}".split(".")[1])
            assert round(float(v), digits) == s, (text, v)


@pytest.mark.slow
def test_the_table1_comparison_of_the_model_documentation():
    """docs/model.md's table "eq. (22) against strip theory" is what ``shipmodel.strip``
    computes for ``Hull.table1()`` with the default frequency rule, and eq. (22)'s column is
    the paper's. The strip values are a snapshot printed to 4-5 significant digits: rtol 2e-3
    lets the last digit move, and anything larger means the page must be updated."""
    import numpy as np

    from shipmodel import Hull, paper_ship, strip_coefficients

    doc = (ROOT / "docs" / "model.md").read_text(encoding="utf-8")
    table = doc.split("### The Table 1 hull", 1)[1]
    res = strip_coefficients(Hull.table1())
    paper = paper_ship()
    for key in "abcdegABCDEG":
        row = re.search(
            rf"^\| `{key}` \[[^]]+\] \| ([-\d.]+) \| ([-\d.]+) \| ([-\d.]+) \|$", table, re.M
        )
        assert row, key
        printed, strip, ratio = (float(v) for v in row.groups())
        assert printed == getattr(paper, key), key
        np.testing.assert_allclose(strip, getattr(res.ship, key), rtol=2e-3, err_msg=key)
        np.testing.assert_allclose(ratio, strip / printed, rtol=2e-2, err_msg=key)  # 2 digits
    assert f"`w_z = {res.omega_heave:.2f} rad/s`, `w_t = {res.omega_pitch:.2f} rad/s`" in doc
    assert f"{res.ship.C / 64.0:.1f} ft^4" in doc
