"""What every benchmark writes besides printing: its tables, with the machine, date and load.

``Recorder(name)`` collects tables (``table(title, columns, rows)``) and ``write()`` puts them
into ``benchmarks/results/<name>.json`` with when and where they were measured: the date
(UTC), the machine (CPU model, cores, OS, Python), the load average before and after (other
work on a shared machine makes every figure slower) and the commit measured. The
documentation's performance page renders these files; nothing restates their numbers.
"""
from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
# when the benchmark started (it imports this module first): the load before it ran
_STARTED = (time.gmtime(), os.getloadavg()[0])


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _commit() -> str:
    """The commit measured; "-dirty" if tracked files other than the results differ from it."""
    def git(*args):
        return subprocess.run(["git", *args], capture_output=True, text=True,
                              cwd=Path(__file__).parent, check=True).stdout.strip()
    try:
        dirty = git("status", "--porcelain", "--untracked-files=no", "--", "..",
                    ":(exclude)results")
        return git("rev-parse", "--short", "HEAD") + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return ""


def machine() -> dict:
    return {"cpu": _cpu_model(), "cores": os.cpu_count(), "os": platform.platform(),
            "python": platform.python_version()}


class Recorder:
    def __init__(self, name: str, description: str = ""):
        self.name, self.description = name, description
        self.start, self.load_before = _STARTED
        self.tables: list[dict] = []

    def table(self, title: str, columns, rows, notes: str = "") -> None:
        """One table: column headers and rows of cells (numbers or text)."""
        self.tables.append({"title": title, "columns": list(columns),
                            "rows": [list(r) for r in rows], "notes": notes})

    def write(self, folder: Path | None = None) -> Path:
        folder = Path(folder or RESULTS)
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"{self.name}.json"
        data = {"benchmark": self.name, "description": self.description,
                "command": " ".join(["python", *sys.argv]),
                "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", self.start),
                "machine": machine(), "commit": _commit(),
                "load": {"before": round(self.load_before, 2),
                         "after": round(os.getloadavg()[0], 2)},
                "tables": self.tables}
        path.write_text(json.dumps(data, indent=1) + "\n")
        print(f"wrote {path}")
        return path
