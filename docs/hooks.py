"""MkDocs hooks: the pages that are generated, not written.

- ``variables.md``: from the tables the FMUs are built from (``docs/gen_variables.py``);
- ``<!-- benchmark NAME -->`` in a page: the tables of ``benchmarks/results/NAME.json``, with
  the machine, date and load they were measured at;
- the sweep's figures (``sweeps/figures/``) are published under ``figures/``.
"""
from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parent.parent
BENCHMARK = re.compile(r"<!--\s*benchmark\s+(\S+)\s*-->")


def _gen_variables():
    spec = importlib.util.spec_from_file_location("gen_variables", Path(__file__).with_name("gen_variables.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def on_files(files, config):
    files.append(File.generated(config, "variables.md", content=_gen_variables().markdown()))
    for png in sorted((ROOT / "sweeps" / "figures").rglob("*.png")):
        uri = "figures/" + png.relative_to(ROOT / "sweeps" / "figures").as_posix()
        files.append(File.generated(config, uri, abs_src_path=str(png)))
    return files


def _cell(x) -> str:
    if isinstance(x, float):
        return f"{x:.3g}" if abs(x) < 1e4 else f"{x:,.0f}"
    return str(x).replace("|", "\\|")


def benchmark_markdown(name: str) -> str:
    """The tables of one benchmark's result file, headed by where and when it ran."""
    path = ROOT / "benchmarks" / "results" / f"{name}.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no result file; run `python benchmarks/{name}.py`")
    data = json.loads(path.read_text())
    m, load = data["machine"], data["load"]
    lines = [f"*`{data['command']}`, {data['date']}, commit `{data['commit'] or '?'}`, "
             f"{m['cpu']} ({m['cores']} cores), Python {m['python']}; load average "
             f"{load['before']} before, {load['after']} after.*", ""]
    for t in data["tables"]:
        if t["title"]:
            lines += [f"**{t['title']}**", ""]
        lines += ["| " + " | ".join(t["columns"]) + " |", "|" + "---|" * len(t["columns"])]
        lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in t["rows"]]
        lines += [""] + ([t["notes"], ""] if t["notes"] else [])
    return "\n".join(lines)


def on_page_markdown(markdown, page, config, files):
    return BENCHMARK.sub(lambda m: benchmark_markdown(m.group(1)), markdown)
