"""The C core, loaded with ctypes: its functions with their signatures, its status codes.

The core (``crane.h``) holds the whole model; this module only loads and binds it. The
library is compiled by :mod:`crane.native_build` the first time it is needed (it says so on
stderr); an FMU carries its library and never compiles (``CRANE_NO_COMPILE``).
The signatures and status codes restate ``crane.h``; a test checks them against it.
"""
from __future__ import annotations

import ctypes
import os

from . import native_build

MESSAGE_SIZE = 1024   # CRANE_MESSAGE_SIZE


class Message(ctypes.Structure):
    """crane_message: a failure (or warning) naming the variable and what to change."""
    _fields_ = [("status", ctypes.c_int), ("warning", ctypes.c_int),
                ("parameter", ctypes.c_int), ("text", ctypes.c_char * MESSAGE_SIZE)]

    @property
    def message(self) -> str:
        return self.text.decode("utf-8", "replace")


# failure codes of crane.h (its enum; checked by a test) that concern an input of the step, not the solution
BAD_INPUT, BAD_TIME, TROLLEY1_OFF, TROLLEY2_OFF = 8, 9, 10, 11
BAD_PARAMETER, NO_STATIC_SOLUTION, BAD_STATE = 12, 13, 14
INPUT_FAILURES = (BAD_INPUT, BAD_TIME, TROLLEY1_OFF, TROLLEY2_OFF)


_P, _int, _double, _void_p = ctypes.POINTER, ctypes.c_int, ctypes.c_double, ctypes.c_void_p
_dbl, _msg = _P(_double), _P(Message)
# name -> (restype, argtypes) of every function of crane.h the package calls
SIGNATURES = {
    "crane_model_size": (ctypes.c_size_t, []),
    "crane_state_size": (ctypes.c_size_t, []),
    "crane_check_parameters": (_int, [_dbl, _msg]),
    "crane_prepare": (_int, [_void_p, _dbl, _msg]),
    "crane_set_tolerances": (_int, [_void_p, _double, _double, _double]),
    "crane_set_relative_tolerance": (_int, [_void_p, _double, _msg]),
    "crane_initialize": (_int, [_void_p, _double, _void_p, _msg]),
    "crane_step": (_int, [_void_p, _void_p, _double, _dbl, _dbl, _msg]),
    "crane_outputs": (_int, [_void_p, _void_p, _dbl, _msg]),
    "crane_time": (_double, [_void_p]),
    "crane_check_state": (_int, [_void_p, _void_p, _msg]),
    "crane_state_vectors": (None, [_void_p, _void_p, _dbl, _dbl, _dbl]),
    "crane_make_state": (None, [_void_p, _double, _dbl, _dbl, _dbl, _dbl, _void_p]),
    "crane_stats": (None, [_void_p, _dbl]),
    "crane_free_equilibrium": (_int, [_void_p, _dbl, _dbl, _msg]),
    "crane_solver_info": (None, [_void_p, _dbl]),
    "crane_equations": (_int, [_void_p, _dbl, _dbl, _dbl, _dbl, _dbl, _dbl, _dbl, _dbl, _dbl]),
    "crane_accelerations": (_int, [_void_p, _dbl, _dbl, _dbl, _dbl, _dbl, _dbl, _dbl]),
    "crane_drive_range": (None, [_double, _double, _double, _double, _dbl, _dbl]),
    "crane_drives_at": (None, [_dbl, _dbl, _double, _dbl, _dbl]),
    "crane_status_text": (ctypes.c_char_p, [_int]),
}


def _bind(lib: ctypes.CDLL) -> ctypes.CDLL:
    for name, (restype, argtypes) in SIGNATURES.items():
        f = getattr(lib, name)
        f.restype, f.argtypes = restype, argtypes
    return lib


def library_path(build: bool = True):
    """Path of the compiled core, compiling it first if it is missing and ``build``."""
    path = native_build.find()
    if path is None:
        if not build:
            raise native_build.KernelBuildError(
                f"compiled core {native_build.library_name()} not found in {native_build.CORE_DIR}")
        path = native_build.build()
    return path


def _load() -> ctypes.CDLL:
    # Inside an FMU the core was built at FMU build time; never invoke a compiler there.
    path = library_path(build=not os.environ.get("CRANE_NO_COMPILE"))
    return _bind(ctypes.CDLL(str(path)))


lib = _load()
MODEL_SIZE = lib.crane_model_size()
STATE_SIZE = lib.crane_state_size()


def new_buffer(size: int):
    """Zeroed memory for a crane_model or crane_state (aligned as doubles)."""
    return (ctypes.c_double * ((size + 7) // 8))()
