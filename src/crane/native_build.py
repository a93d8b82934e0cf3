"""Building the C core into a shared library for this Python, with zig (PyPI ``ziglang``).

The library is named after a hash of the core's sources, the generated ``crane_config.h``
and the compiler flags, so a changed source or table never loads a stale binary. It is
compiled once, by :func:`build`, when :mod:`crane.native` finds no current library; zig
comes with the package's dependencies, so no system C compiler is needed. The flags are the
standalone FMUs' (:mod:`crane.toolchain`): the same sources give the same bits here and in
every FMU.
"""
from __future__ import annotations

import hashlib
import os
import platform
import sys
import tempfile
from pathlib import Path

from . import core as _core_package
from . import native_config, toolchain

CORE_DIR = Path(_core_package.__file__).resolve().parent
CORE_SOURCES = tuple(CORE_DIR / f for f in (
    "crane.c", "prepare.c", "statics.c", "equations.c", "linalg.c", "drives.c", "dop853.c",
    "radau5.c", "stiff.c", "validity.c", "outputs.c", "messages.c", "detmath.c"))
CORE_HEADERS = tuple(CORE_DIR / f for f in ("crane.h", "model.h", "dop853.h", "radau5.h", "detmath.h", "linalg.h"))
# Results must not depend on the building machine: no -march=native, no contraction into
# FMA; no -ffast-math (the core relies on IEEE semantics: isfinite checks, exact sums).
CFLAGS_PORTABLE = ("-std=c99", "-O3", "-fno-math-errno", "-ffp-contract=off")
LIBRARY_PREFIX = "_kernel-"


class KernelBuildError(RuntimeError):
    """The core could not be compiled (the message has the compiler's output)."""


def host_target() -> toolchain.Target | None:
    """The zig target of this machine's Python: the standalone FMUs' Linux target on x86-64
    Linux (the same binary code as the FMUs), else zig's native target (None)."""
    if sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64"):
        return toolchain.LINUX
    if sys.platform == "win32" and platform.machine() in ("x86_64", "AMD64"):
        return toolchain.WINDOWS
    return None


def library_name() -> str:
    """File name of the library compiled from the current sources and tables."""
    digest = hashlib.sha256(" ".join(CFLAGS_PORTABLE).encode())
    digest.update(native_config.header_text().encode())
    for path in (*CORE_SOURCES, *CORE_HEADERS):
        digest.update(path.name.encode() + path.read_bytes())
    suffix = ".dll" if sys.platform == "win32" else ".dylib" if sys.platform == "darwin" else ".so"
    return f"{LIBRARY_PREFIX}{platform.machine()}-{digest.hexdigest()[:16]}{suffix}"


def candidates() -> list[Path]:
    """Where the library may be: beside the sources (a checkout, an FMU's bundle), else a
    user cache folder (an installation that is not writable)."""
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "elastic-crane"
    name = library_name()
    return [CORE_DIR / name, cache / name]


def find() -> Path | None:
    """The current library if it was built, else None."""
    return next((p for p in candidates() if p.is_file()), None)


def build(progress=None) -> Path:
    """Compile the library into the first writable candidate folder; return its path.
    ``progress(text)`` is told what happens (default: a line on stderr)."""
    say = progress or (lambda text: print(text, file=sys.stderr, flush=True))
    errors = []
    for path in candidates():
        say(f"crane: compiling the C core with zig into {path} (once for these sources; "
            "on a new machine zig first fills its cache, about a minute)")
        try:
            _compile(path)
            return path
        except OSError as exc:  # folder not writable: try the next one
            errors.append(f"{path.parent}: {exc}")
    raise KernelBuildError("could not build the crane's C core: " + "; ".join(errors))


def _compile(target_path: Path) -> None:
    target = host_target()
    target_path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target_path.parent, prefix=".build-") as tmp:
        native_config.write(tmp)
        out = Path(tmp) / target_path.name
        try:
            toolchain.compile_shared(target, CORE_SOURCES, [tmp, CORE_DIR], out, CFLAGS_PORTABLE)
        except toolchain.ToolchainError as e:
            raise KernelBuildError(str(e)) from None
        os.replace(out, target_path)  # atomic: concurrent builders never see a partial file
