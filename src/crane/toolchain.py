"""The project's one C compiler: zig's ``cc`` (PyPI package ``ziglang``).

One pinned compiler, installed by pip with the project, builds everything the project
compiles (the core library this package loads, the standalone FMUs' binaries for Linux and
Windows, the tests' C hosts) on any x86-64 Linux machine, with no system compiler, no
system package and no root:

- Linux: ``x86_64-linux-gnu.2.17``, a shared library that needs nothing newer than
  glibc 2.17 (a system gcc links against the building machine's glibc, e.g. ``exp@GLIBC_2.29``
  on Debian 12, and the library then fails to load on older distributions);
- Windows: ``x86_64-windows-gnu``, a DLL that imports only Windows system DLLs
  (``KERNEL32`` and the Universal C Runtime, part of Windows since Windows 10).

Both with the baseline x86-64 instruction set (``-mcpu=x86_64``), never the building CPU's,
and ``-ffp-contract=off``: the binaries, and so the results, do not depend on the machine
that built them. Zig fills a cache of its C runtimes once per machine (``~/.cache/zig``;
about a minute for Windows), later builds take seconds.
"""
from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path


class ToolchainError(RuntimeError):
    """The compiler is missing or failed (the message has its output)."""


@dataclass(frozen=True)
class Target:
    name: str               # linux, windows
    zig: str                # zig's target triple
    fmi2_platform: str      # binaries/<this> in an FMI 2.0 FMU
    fmi3_platform: str      # binaries/<this> in an FMI 3.0 FMU
    suffix: str             # shared library file name suffix
    flags: tuple[str, ...]  # target-specific compiler flags
    libs: tuple[str, ...]


LINUX = Target("linux", "x86_64-linux-gnu.2.17", "linux64", "x86_64-linux", ".so",
               ("-fPIC", "-fvisibility=hidden"), ("-lm",))
WINDOWS = Target("windows", "x86_64-windows-gnu", "win64", "x86_64-windows", ".dll", (), ())
TARGETS = (LINUX, WINDOWS)

# Every binary: the baseline CPU, no contraction of a*b + c into an FMA (the core's own
# flags, crane.native_build.CFLAGS_PORTABLE, come on top).
COMMON_FLAGS = ("-mcpu=x86_64", "-ffp-contract=off", "-Wall")


def zig_cc() -> list[str]:
    """The command that runs zig's C compiler (from the ``ziglang`` package)."""
    if importlib.util.find_spec("ziglang") is None:
        raise ToolchainError("the standalone FMUs are compiled with zig: install the PyPI package "
                             "ziglang into this environment (pip install -e . installs it)")
    return [sys.executable, "-m", "ziglang", "cc"]


def _run(cmd: list[str], what: str) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise ToolchainError(f"{what} failed:\n{' '.join(cmd)}\n{proc.stdout}{proc.stderr}".rstrip())


def compile_objects(target: Target, sources, include_dirs, defines: dict[str, str], out_dir: Path,
                    extra_flags=()) -> list[Path]:
    """Compile each C source for target into an object file in out_dir; return them.

    ``defines`` become ``-DNAME=VALUE`` (values are C tokens, e.g. a quoted string).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    common = [*zig_cc(), "-target", target.zig, *COMMON_FLAGS, *target.flags, *extra_flags, "-c"]
    common += [f"-I{d}" for d in include_dirs] + [f"-D{k}={v}" for k, v in defines.items()]
    objects = []
    for source in sources:
        obj = out_dir / f"{Path(source).stem}.o"
        _run([*common, "-o", str(obj), str(source)], f"compiling {Path(source).name} for {target.zig}")
        objects.append(obj)
    return objects


def link_shared(target: Target, objects, out: Path) -> Path:
    """Link object files into one shared library ``out`` for target; return out.

    Zig writes an import library and debug information beside a DLL: they are left in a
    scratch folder, only the library itself is kept.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="crane_cc_") as scratch:
        built = Path(scratch) / out.name
        cmd = [*zig_cc(), "-target", target.zig, *COMMON_FLAGS, "-shared", "-o", str(built),
               *[str(o) for o in objects], *target.libs]
        _run(cmd, f"linking {out.name} for {target.zig}")
        shutil.copyfile(built, out)
    return out


def compile_shared(target: Target | None, sources, include_dirs, out: Path, extra_flags=()) -> Path:
    """One shared library ``out`` straight from C sources, for target (None: zig's native
    target with the baseline CPU of its architecture); return out."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    # every function exported: ctypes calls the core's functions by name
    flags = [f for f in target.flags if not f.startswith("-fvisibility")] if target else ["-fPIC"]
    where = ["-target", target.zig, *COMMON_FLAGS, *flags] if target else \
        ["-mcpu=baseline", "-ffp-contract=off", *flags]
    libs = target.libs if target else ("-lm",)
    with tempfile.TemporaryDirectory(prefix="crane_cc_") as scratch:
        built = Path(scratch) / out.name
        cmd = [*zig_cc(), *where, *extra_flags, "-shared", "-o", str(built)]
        cmd += [f"-I{d}" for d in include_dirs] + [str(s) for s in sources] + list(libs)
        _run(cmd, f"compiling {out.name}" + (f" for {target.zig}" if target else ""))
        shutil.copyfile(built, out)
    return out


def compile_executable(target: Target, sources, include_dirs, out: Path, extra_flags=()) -> Path:
    """A program for target (the tests' C hosts for Windows); return its path."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="crane_cc_") as scratch:
        built = Path(scratch) / out.name
        cmd = [*zig_cc(), "-target", target.zig, *COMMON_FLAGS, "-O2", *extra_flags, "-o", str(built)]
        cmd += [f"-I{d}" for d in include_dirs] + [str(s) for s in sources] + list(target.libs)
        _run(cmd, f"compiling {out.name} for {target.zig}")
        shutil.copyfile(built, out)
        shutil.copymode(built, out)   # a program: keep it executable
    return out
