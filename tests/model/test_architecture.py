"""The layout's rules (README, "Architecture"): no import cycles, nothing imports upward,
the ctypes layer agrees with crane.h, and the core builds with zig alone."""
from __future__ import annotations

import ast
import ctypes
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from crane import native, native_build
from support import ROOT

PACKAGES = ("crane", "crane_build", "crane_scenarios")
# which package may import which: each only from those below it
LAYERS = {"crane": set(), "crane_build": {"crane"}, "crane_scenarios": {"crane", "crane_build"}}


def _modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in sorted((ROOT / "src" / package).rglob("*.py")):
            parts = path.relative_to(ROOT / "src").with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            found[name] = path
    return found


def _imports(name: str, path: Path, modules) -> set[str]:
    """The project's modules that module `name` imports anywhere in its text (function
    bodies too: a cycle through a deferred import is still a cycle)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")
                base = ".".join(up[:len(up) - node.level + 1] + ([base] if base else []))
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        for target in targets:
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


def _graph():
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def test_no_import_cycles():
    graph = _graph()
    # a package's __init__ hands on names of its modules: the edge module -> its own package
    # is the package's name, not a cycle
    def edges(m):
        return {t for t in graph[m] if not m.startswith(t + ".")}

    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for t in sorted(edges(m)):
            if state.get(t) == "open":
                cycle = stack[stack.index(t):] + [t]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if t not in state:
                visit(t)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m)


def test_nothing_imports_upward():
    for module, targets in _graph().items():
        own = module.split(".")[0]
        for t in targets:
            other = t.split(".")[0]
            assert other == own or other in LAYERS[own], f"{module} imports {t} (upward)"


def test_installed_code_does_not_reach_into_the_checkout():
    for path in _modules().values():
        text = path.read_text()
        assert "parent.parent" not in text and "parents[" not in text, path


# --------------------------------------------------------------------------- crane.h

_C_TYPES = {"int": ctypes.c_int, "double": ctypes.c_double, "size_t": ctypes.c_size_t,
            "void": None, "const char *": ctypes.c_char_p}


def _prototypes() -> dict[str, tuple[str, list[str]]]:
    text = re.sub(r"/\*.*?\*/", "", (native_build.CORE_DIR / "crane.h").read_text(), flags=re.S)
    found = {}
    for ret, name, args in re.findall(r"^([\w ]+?\**)\s*\b(crane_\w+)\(([^)]*)\);", text, flags=re.M):
        found[name] = (ret.strip(), [a.strip() for a in args.split(",") if a.strip() not in ("", "void")])
    return found


def _ctype(c: str):
    c = " ".join(c.replace("*", " * ").split())
    c = re.sub(r"\s+\w+$", "", c) if not c.endswith("*") else c     # drop the parameter's name
    if c in ("const char *", "const char * "):
        return ctypes.c_char_p
    if c.endswith("*"):
        base = c.replace("const ", "").rstrip("* ").strip()
        return {"double": ctypes.POINTER(ctypes.c_double),
                "crane_message": ctypes.POINTER(native.Message)}.get(base, ctypes.c_void_p)
    return _C_TYPES[c.replace("const ", "")]


def test_ctypes_signatures_are_crane_h():
    prototypes = _prototypes()
    assert set(native.SIGNATURES) <= set(prototypes), set(native.SIGNATURES) - set(prototypes)
    for name, (restype, argtypes) in native.SIGNATURES.items():
        ret, args = prototypes[name]
        assert _ctype(ret + " x") == restype or (ret == "const char *" and restype is ctypes.c_char_p), name
        assert [_ctype(a) for a in args] == list(argtypes), name


def test_status_codes_are_crane_h():
    text = (native_build.CORE_DIR / "crane.h").read_text()
    codes = {k: int(v) for k, v in re.findall(r"CRANE_(\w+) = (\d+)", text)}
    for name in ("BAD_INPUT", "BAD_TIME", "TROLLEY1_OFF", "TROLLEY2_OFF", "BAD_PARAMETER",
                 "NO_STATIC_SOLUTION", "BAD_STATE"):
        assert getattr(native, name) == codes[name], name
    assert native.MESSAGE_SIZE == int(re.search(r"#define CRANE_MESSAGE_SIZE (\d+)", text).group(1))
    assert ctypes.sizeof(native.Message) == 3 * ctypes.sizeof(ctypes.c_int) + native.MESSAGE_SIZE


# --------------------------------------------------------------------------- one toolchain

@pytest.mark.slow
def test_builds_and_imports_with_no_c_compiler_on_path(tmp_path):
    """The package from a wheel, with PATH holding no cc or gcc: pip builds it (pure
    Python), and its first import compiles the core with zig (and says so)."""
    bare = tmp_path / "bin"
    bare.mkdir()
    env = {"PATH": str(bare), "HOME": str(tmp_path), "XDG_CACHE_HOME": str(tmp_path / "cache"),
           "ZIG_GLOBAL_CACHE_DIR": os.environ.get("ZIG_GLOBAL_CACHE_DIR",
                                                  str(Path.home() / ".cache" / "zig"))}
    wheel = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps",
                            "-q", "-w", str(tmp_path / "wheel"), str(ROOT)],
                           env=env, capture_output=True, text=True, timeout=300)
    assert wheel.returncode == 0, wheel.stdout + wheel.stderr
    [whl] = (tmp_path / "wheel").glob("*.whl")
    site = tmp_path / "site"
    zipfile.ZipFile(whl).extractall(site)
    assert not list((site / "crane" / "core").glob(native_build.LIBRARY_PREFIX + "*"))
    code = ("import crane; r = crane.simulate(crane.Parameters(), 0.5, 0.01); "
            "print(crane.native.library_path(build=False)); print(r['cargo.z'][-1])")
    env["PYTHONPATH"] = str(site)
    run = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert "compiling the C core with zig" in run.stderr
    library, z = run.stdout.split()
    assert Path(library).parent == site / "crane" / "core"
    assert 3.0 < float(z) < 4.0
    again = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path,
                           capture_output=True, text=True, timeout=120)
    assert again.returncode == 0 and "compiling" not in again.stderr   # current: nothing built
