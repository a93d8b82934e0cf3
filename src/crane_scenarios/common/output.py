"""Output folders written whole or not at all.

A study writes into a hidden staging folder next to its output folder, which replaces the
output folder only when complete: a failed or interrupted run leaves the previous results
untouched and no half-written folder under the output name. A folder is replaced only if
it holds the study's marker file (an earlier output of the same study) or is empty.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path


class OutputError(RuntimeError):
    """The output folder cannot be written (the message says why and what to do)."""


def check_target(out: Path, marker: str) -> None:
    """Refuse to replace a folder that is not an earlier output of this study."""
    if out.exists():
        if not out.is_dir():
            raise OutputError(f"--out {out}: exists and is not a folder")
        if any(out.iterdir()) and not (out / marker).is_file():
            raise OutputError(f"--out {out}: the folder exists, is not empty and holds no {marker} "
                              "(not an output of crane-scenarios); refusing to replace it — "
                              "choose another --out")


def _publish(staging: Path, out: Path) -> None:
    """Move the complete staging folder to out, replacing an earlier output."""
    old = None
    if out.exists():
        old = out.parent / f".{out.name}.old-{os.getpid()}"
        os.replace(out, old)
    try:
        os.replace(staging, out)
    except BaseException:
        if old is not None:
            os.replace(old, out)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


@contextmanager
def staged(out, marker: str):
    """``with staged(out, "manifest.json") as folder:`` write into folder; on success it
    becomes ``out`` (replacing an earlier output), on failure it is removed."""
    out = Path(out).resolve()
    check_target(out, marker)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(staging, 0o777 & ~umask)  # mkdtemp makes it private; the result should not be
    try:
        yield staging
        _publish(staging, out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
