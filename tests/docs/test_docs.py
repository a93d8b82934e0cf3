"""The documentation: the site builds without a broken link, its variable reference equals the
built FMUs' modelDescriptions, and every Python example in it and in the README runs.

A fenced ``python`` block runs unless the line before it is ``<!-- snippet: no-run REASON -->``
(for an example that needs a Dask scheduler of the reader's, say). Each block runs in a fresh
interpreter in a scratch folder that holds the repository's data folders and the FMUs of
this session's build as ``dist/``, so an example may use the paths a reader's clone has.
"""
from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import read_model_description

from support import ROOT

DOCS = ROOT / "docs"
PAGES = [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]
NO_RUN = re.compile(r"<!--\s*snippet:\s*no-run\b(.*?)-->")
FENCE = re.compile(r"^```python[^\n]*\n(.*?)^```", re.S | re.M)


def _gen_variables():
    spec = importlib.util.spec_from_file_location("gen_variables", DOCS / "gen_variables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def snippets(path: Path):
    """(line, code, reason not to run or None) of every fenced python block of a page."""
    text = path.read_text()
    for m in FENCE.finditer(text):
        before = text[:m.start()].rstrip("\n").rsplit("\n", 1)[-1]
        skip = NO_RUN.search(before)
        yield text.count("\n", 0, m.start()) + 1, m.group(1), (skip.group(1).strip() or "marked") if skip else None


SNIPPETS = [pytest.param(page, line, code, id=f"{page.relative_to(ROOT)}:{line}",
                         marks=[pytest.mark.skip(reason=f"no-run: {reason}")] if reason else [])
            for page in PAGES for line, code, reason in snippets(page)]


def test_the_pages_have_snippets_and_few_are_skipped():
    assert len(SNIPPETS) >= 4
    skipped = [p for p in SNIPPETS if p.marks]
    assert len(skipped) <= len(SNIPPETS) // 2, [p.id for p in skipped]


@pytest.fixture(scope="module")
def workspace(tmp_path_factory, built_fmus) -> Path:
    """A folder laid out as a reader's clone: the data folders, and dist/ with the FMUs."""
    work = tmp_path_factory.mktemp("snippets")
    for name in ("scenarios", "sweeps"):
        (work / name).symlink_to(ROOT / name)
    # a copy: the system structure file names its FMUs relative to itself (../../dist)
    shutil.copytree(ROOT / "systems", work / "systems")
    (work / "dist").symlink_to(built_fmus)
    return work


@pytest.mark.parametrize("page, line, code", SNIPPETS)
def test_snippet_runs(page, line, code, workspace):
    proc = subprocess.run([sys.executable, "-c", code], cwd=workspace, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, (f"{page.name}:{line}: the example fails:\n{code}\n"
                                  f"{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}")


def test_mkdocs_build_strict(tmp_path):
    """No broken link, anchor or API reference (strict mode turns every warning into an error)."""
    site = tmp_path / "site"
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(site)],
                          cwd=ROOT, capture_output=True, text=True, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-5000:]
    for page in ("index.html", "variables/index.html", "api/index.html", "performance/index.html"):
        assert (site / page).is_file(), page
    assert "girder.EIw" in (site / "variables" / "index.html").read_text()
    assert "<!-- benchmark" not in (site / "performance" / "index.html").read_text()
    assert 'class="doc doc-object' in (site / "api" / "index.html").read_text()


# --------------------------------------------------------------------------- variables

FMI3_KINDS = {"Float64": "Real", "Int32": "Integer", "Boolean": "Boolean"}


def _page_tables(markdown: str) -> dict[str, list[tuple]]:
    """Section title -> the rows of its table, as tuples of cell strings."""
    tables, section = {}, None
    for line in markdown.splitlines():
        if line.startswith("## "):
            section = line[3:].strip()
        elif line.startswith("| `"):
            cells = tuple(c.strip() for c in re.split(r"(?<!\\)\|", line.strip()[1:-1]))
            tables.setdefault(section, []).append(cells)
    return tables


def _described(md, cells) -> list[tuple]:
    """The rows the page would show for a built modelDescription (fmpy's reading of it)."""
    rows = []
    for v in md.modelVariables:
        kind = FMI3_KINDS.get(v.type, v.type)
        start = None if v.start is None else {"Real": float, "Integer": int,
                                               "Boolean": lambda s: str(s).lower() == "true"}[kind](v.start)
        lo = None if v.min is None else float(v.min)
        hi = None if v.max is None else float(v.max)
        rows.append(cells(v.name, v.valueReference, v.causality, kind, v.unit or "",
                          v.displayUnit or "", lo, hi, start, v.description or ""))
    return sorted(rows, key=lambda r: int(r[1]))


@pytest.mark.parametrize("fmu, section", [
    ("ElasticDualTrolleyCrane.fmu", "The crane FMUs"),
    ("standalone/ElasticDualTrolleyCrane.fmu", "The crane FMUs"),
    ("standalone/ElasticDualTrolleyCrane-fmi3.fmu", "The crane FMUs"),
    ("standalone/AntiSwayController.fmu", "The controller FMU"),
    ("standalone/AntiSwayController-fmi3.fmu", "The controller FMU"),
])
def test_variable_page_equals_the_model_description(built_fmus, fmu, section):
    gen = _gen_variables()
    page = _page_tables(gen.markdown())[section]
    md = read_model_description(str(built_fmus / fmu))
    built = _described(md, gen.cells)
    if md.fmiVersion.startswith("3"):
        from crane_build.description import FMI3_TIME_VR

        time_row = [r for r in built if r[0] == "`time`"]
        assert len(time_row) == 1 and time_row[0][1] == str(FMI3_TIME_VR)
        built = [r for r in built if r[0] != "`time`"]
    assert len(page) == len(built)
    for shown, real in zip(page, built):
        assert shown == real


def test_readme_variables_equal_the_tables():
    """The README's table of the variables users touch first: name, value reference,
    causality, unit and description as the crane FMUs' table has them."""
    gen = _gen_variables()
    table = {r[0]: r for r in gen.rows(gen.fmu_variables()["crane"])}
    shown = [tuple(c.strip() for c in line.strip()[1:-1].split(" | "))
             for line in (ROOT / "README.md").read_text().splitlines() if line.startswith("| `")
             and line.count(" | ") == 4]
    assert len(shown) >= 8
    for name, vr, causality, unit, description in shown:
        want = table[name]
        assert (vr, causality, unit, description) == (want[1], want[2], want[4], want[9]), name
