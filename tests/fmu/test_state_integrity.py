"""A corrupt serialized state is refused, by every FMU that serializes its state.

The standalone FMUs (FMI 2.0 and 3.0, fmu_src/standalone/instance.c) end a serialized state
with the CRC-32 of every byte before it (zlib's CRC-32), as does the pythonfmu slave
(fmu_src/ElasticDualTrolleyCrane.py). Each test corrupts a state of a running instance in
many random ways (flipped bytes, single bits, truncation, bytes appended, a byte changed in
the header, in the parameters, in the core's state with the integrator's data, in the
checksum) and checks that deserialization fails with a logged message and leaves the
instance as it was: its own serialized state is the same bytes afterwards (that is every
variable, the mode and the core's state), and it goes on to step exactly as an untouched
instance.
"""
from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.simulation import apply_start_values, instantiate_fmu

import crane
from support.fmi import LOG, fmi3_logger, logged, route_fmi2_log

IN_VR = [i.vr for i in crane.INPUTS]
OUT_VR = [o.vr for o in crane.OUTPUTS]
DT = 0.01
ERROR = 3
# pythonfmu's binary reports an exception of the slave as fmi2Fatal; the slave has logged
# the message at status error before (README, "Which FMU where")
PYTHONFMU_FAILURE = 4
# the standalone format (instance.c): a 72-byte header, then the saved instance (mode and
# ready as int32; t0, the model's t0, the tolerance and the model's, parameters, inputs,
# outputs, the model's parameters as doubles), then the core's state, then the CRC-32
HEADER = 72
NPAR, NIN, NOUT = len(crane.PARAMETERS), len(crane.INPUTS), len(crane.OUTPUTS)
PAR = HEADER + 4 + 4 + 4 * 8
MODEL_PAR = PAR + 8 * (NPAR + NIN + NOUT)
CORE_STATE = MODEL_PAR + 8 * NPAR


@pytest.fixture(autouse=True)
def fmi2_log():
    route_fmi2_log()


def corruptions(data: bytes, regions: dict[str, tuple[int, int]], n: int, seed: int):
    """n corrupt copies of data, (kind, bytes), cycling through the kinds: bytes flipped at
    random anywhere, a single bit, truncation, bytes appended, and one byte changed in each
    of the regions (name -> [start, end) offsets)."""
    rng = np.random.default_rng(seed)
    size = len(data)
    kinds = ["flipped bytes", "one bit", "truncated", "appended", *regions]
    for k in range(n):
        kind = kinds[k % len(kinds)]
        bad = bytearray(data)
        if kind == "flipped bytes":
            for i in rng.choice(size, int(rng.integers(1, 21)), replace=False):
                bad[i] ^= int(rng.integers(1, 256))
        elif kind == "one bit":
            bad[int(rng.integers(size))] ^= 1 << int(rng.integers(8))
        elif kind == "truncated":
            bad = bad[:int(rng.integers(0, size))]
        elif kind == "appended":
            bad += bytes(rng.integers(0, 256, int(rng.integers(1, 17)), dtype=np.uint8))
        else:
            lo, hi = regions[kind]
            bad[int(rng.integers(lo, hi))] ^= int(rng.integers(1, 256))
        assert bytes(bad) != data
        yield kind, bytes(bad)


class Standalone:
    """One instance of a standalone FMU in fmpy, with its FMI version's calls."""

    def __init__(self, fmu, tmp, start_values):
        self.md = read_model_description(str(fmu))
        self.fmi3 = self.md.fmiVersion.startswith("3")
        self.slave = instantiate_fmu(extract(str(fmu), str(tmp)), self.md,
                                     logger=fmi3_logger if self.fmi3 else None)
        if self.fmi3:
            assert apply_start_values(self.slave, self.md, start_values) == {}
            self.slave.enterInitializationMode(startTime=0.0)
        else:
            self.slave.setupExperiment(startTime=0.0)
            self.slave.enterInitializationMode()
            assert apply_start_values(self.slave, self.md, start_values) == {}
        self.slave.exitInitializationMode()
        self.t = 0.0
        self.fn = "fmi3DeserializeFMUState" if self.fmi3 else "fmi2DeSerializeFMUstate"

    def step(self, accel):
        s = self.slave
        (s.setFloat64 if self.fmi3 else s.setReal)(IN_VR, list(accel))
        s.doStep(self.t, DT)
        self.t += DT
        return np.array((s.getFloat64 if self.fmi3 else s.getReal)(OUT_VR))

    def serialized(self) -> bytes:
        s = self.slave
        if self.fmi3:
            state = s.getFMUState()
            data = bytes(s.serializeFMUState(state))
            s.freeFMUState(state)
        else:
            state = s.getFMUstate()
            data = bytes(s.serializeFMUstate(state))
            s.freeFMUstate(state)
        return data

    def deserialize(self, data: bytes):
        s = self.slave
        return (s.deserializeFMUState if self.fmi3 else s.deSerializeFMUstate)(data)

    def free(self):
        self.slave.terminate()
        self.slave.freeInstance()


def assert_refused(fmu, data: bytes, cases) -> None:
    """Every corrupt case fails with an FMI error and a message naming the function, and
    the instance is as it was: the same serialized bytes, the same next steps."""
    for kind, bad in cases:
        LOG.clear()
        with pytest.raises(FMICallException) as info:
            fmu.deserialize(bad)
        assert info.value.status == ERROR, (kind, str(info.value))
        messages = logged(ERROR)
        assert fmu.fn in messages and ("corrupt" in messages or "not a serialized state" in messages
                                       or "another version" in messages), (kind, messages)
        assert fmu.serialized() == data, f"{kind}: the failed deserialization changed the instance"


@pytest.mark.parametrize("which, n", [("standalone_fmu", 1000), ("fmi3_fmu", 200)])
def test_corrupt_standalone_states_are_refused_and_change_nothing(which, n, request, tmp_path):
    """1,000 corrupt states (FMI 2.0; 200 for FMI 3.0, the same instance.c) of a crane in
    motion, with more modes and damping, every kind of corruption: every one refused."""
    params = {"girder.modes": 3, "rope.modes": 2, "girder.zeta": 0.01, "init.thetaY1": 0.03}
    a = Standalone(request.getfixturevalue(which), tmp_path / "a", params)
    b = Standalone(request.getfixturevalue(which), tmp_path / "b", params)
    try:
        for _ in range(50):
            a.step((0.02, 0.01, -0.01))
            b.step((0.02, 0.01, -0.01))
        data = a.serialized()
        assert len(data) > CORE_STATE + 64
        # the checksum is documented as zlib's CRC-32 of the bytes before it
        assert struct.unpack("<I", data[-4:])[0] == zlib.crc32(data[:-4])
        regions = {"header": (0, HEADER), "mode": (HEADER, PAR), "parameters": (PAR, MODEL_PAR),
                   "model parameters": (MODEL_PAR, CORE_STATE),
                   "core state": (CORE_STATE, len(data) - 4), "checksum": (len(data) - 4, len(data))}
        assert_refused(a, data, corruptions(data, regions, n, seed=19))
        # the refused instance steps on exactly as the untouched one ...
        for _ in range(20):
            np.testing.assert_array_equal(a.step((-0.01, 0.0, 0.02)), b.step((-0.01, 0.0, 0.02)))
        # ... and the intact state is still accepted
        a.deserialize(data)
    finally:
        a.free()
        b.free()


def _slave_class(crane_fmu, folder):
    """The pythonfmu FMU's slave class, imported from the FMU's own resources."""
    import importlib.util
    import sys

    resources = Path(extract(str(crane_fmu), str(folder))) / "resources"
    sys.path.insert(0, str(resources))
    try:
        spec = importlib.util.spec_from_file_location("crane_slave_under_test",
                                                      resources / "ElasticDualTrolleyCrane.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(resources))
    return module


def test_corrupt_pythonfmu_states_are_refused_and_change_nothing(crane_fmu, tmp_path):
    """The pythonfmu slave's state (a JSON header and the core's state) is refused in the
    same 1,000 ways (its regions: the JSON header, the core's state, the checksum). The
    slave raises, which pythonfmu's binary reports as fmi2Fatal, after which pythonfmu's
    instance is unusable (FMI's fatal: a later call may crash the process): so the 1,000
    go through the slave's own deserialization (the code the binary calls), and one
    through the FMU, which must fail with status fatal and leave its state unchanged."""
    md = read_model_description(str(crane_fmu))
    # pythonfmu passes messages on only with debug logging on
    slave = instantiate_fmu(extract(str(crane_fmu), str(tmp_path / "fmu")), md, debug_logging=True)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    try:
        for k in range(30):
            slave.setReal(IN_VR, [0.02, 0.01, -0.01])
            slave.doStep(k * DT, DT)
        state = slave.getFMUstate()
        data = bytes(slave.serializeFMUstate(state))
        slave.freeFMUstate(state)
        assert struct.unpack("<I", data[-4:])[0] == zlib.crc32(data[:-4])
        json_end = data.index(b"}") + 1
        regions = {"header": (0, json_end), "core state": (json_end, len(data) - 4),
                   "checksum": (len(data) - 4, len(data))}
        module = _slave_class(crane_fmu, tmp_path / "slave")
        from_bytes = module.ElasticDualTrolleyCrane._fmu_state_from_bytes
        assert from_bytes(data)["model"] is not None          # the intact state is taken
        for kind, bad in corruptions(data, regions, 1000, seed=18):
            with pytest.raises(module.FmuError, match="fmi2DeSerializeFMUstate: (corrupt|the bytes are not)"):
                from_bytes(bad)
        LOG.clear()
        kind, bad = next(corruptions(data, regions, 1, seed=7))
        with pytest.raises(FMICallException) as info:
            slave.deSerializeFMUstate(bad)
        assert info.value.status == PYTHONFMU_FAILURE, (kind, str(info.value))
        assert "corrupt serialized state" in logged(), logged()
        state = slave.getFMUstate()
        assert bytes(slave.serializeFMUstate(state)) == data
        slave.freeFMUstate(state)
    finally:
        slave.terminate()
        slave.freeInstance()
