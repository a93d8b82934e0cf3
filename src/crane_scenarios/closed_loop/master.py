"""The crane FMU and the controller FMU co-simulated in a closed loop, two ways.

- ``run_fmpy``: an fmpy master loop in the order of libcosim's fixed-step algorithm (Jacobi):
  step both FMUs with the inputs they hold, then read every output and set every input
  (and once after initialization). Each connection is therefore one communication step
  late: the controller's output computed from the crane's state at t_k acts on the crane
  over [t_k+1, t_k+2].
- ``run_libcosim``: libcosim through libcosimpy from a system structure file
  (``systems/closed_loop/OspSystemStructure.xml``, or one written by ``write_osp`` for other
  FMU paths and start values), loaded with ``CosimExecution.from_osp_config_file``.

Both return the time series of the crane's outputs and the controller's outputs (named
``controller.<output>``), one row per communication point after the start, t0 + h to
t0 + duration (libcosim's observer keeps no sample of the initial point), SI units.
"""
from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

# the shipped system structure file, relative to the clone's root (the working folder)
SYSTEM = Path("systems") / "closed_loop" / "OspSystemStructure.xml"
OSP_NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
CRANE, CONTROLLER = "crane", "controller"
MEASURED = ("girder.y", "girder.speed", "trolley1.x", "trolley1.speed", "trolley2.x",
            "trolley2.speed", "rope1.thetaX", "rope1.thetaY", "rope2.thetaX", "rope2.thetaY",
            "rope1.thetaXRate", "rope1.thetaYRate", "rope2.thetaXRate", "rope2.thetaYRate")
COMMANDS = ("girder.a", "trolley1.a", "trolley2.a")
# The shipped closed loop, one declaration for its OSP file, its SSD and its .ssp archive
# (closed_loop.ssp): the FMUs as build_fmu.py writes them under dist/ (switching an FMU is
# one line here), then the baseline girder travel of 6 m under LQR. Regenerate the shipped
# files from the clone's root with python -c "from crane_scenarios.closed_loop import
# master, ssp; master.write_shipped(); ssp.write_shipped()".
SHIPPED_FMUS = {"crane": "standalone/ElasticDualTrolleyCrane.fmu",
                "controller": "standalone/AntiSwayController.fmu"}
SHIPPED_ARGS = (Path("../../dist") / SHIPPED_FMUS["crane"], Path("../../dist") / SHIPPED_FMUS["controller"],
                {}, {"mode": 1, "target.y": 6.0, "target.x": 4.0, "limit.aGirder": 0.1,
                     "limit.vGirder": 0.5, "limit.aTrolley": 0.1, "limit.vTrolley": 0.5}, 0.01, 45.0)
# (from simulator, variable) -> (to simulator, variable): every connection of the loop
CONNECTIONS = tuple(((CRANE, n), (CONTROLLER, n)) for n in MEASURED) + \
              tuple(((CONTROLLER, n), (CRANE, n)) for n in COMMANDS)


def _columns(crane_md, controller_md):
    crane_out = [v.name for v in crane_md.modelVariables if v.causality == "output"]
    return crane_out, [f"controller.{n}" for n in COMMANDS]


def _buffer(slave, names):
    """(value references, count, values) as ctypes arguments of fmi2Get/SetReal for the
    variables names of slave, and a numpy view of the values."""
    import ctypes
    n = len(names)
    vr = (ctypes.c_uint * n)(*slave.vrs(names))
    values = (ctypes.c_double * n)()
    return (vr, n, values), np.ctypeslib.as_array(values)


class _Slave:
    """One FMU instance in fmpy, with access by name."""

    def __init__(self, path, name, start_values, t0):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        from fmpy.simulation import apply_start_values

        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        # errors and warnings only: pythonfmu's binary logs nothing, errors included, unless
        # logging is on; the standalone FMUs log more in category logAll
        self.fmu.instantiate(loggingOn=True)
        self.fmu.setDebugLogging(True, ["logStatusWarning", "logStatusError"])
        self.fmu.setupExperiment(startTime=t0)
        self.fmu.enterInitializationMode()
        apply_start_values(self.fmu, self.md, dict(start_values))
        self.fmu.exitInitializationMode()

    def vrs(self, names):
        return [self.vr[n] for n in names]

    def free(self):
        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.dir, ignore_errors=True)


def run_fmpy(crane_fmu, controller_fmu, crane_start: dict, controller_start: dict,
             duration: float, step: float, t0: float = 0.0, start_row: bool = False) -> np.ndarray:
    """The closed loop with an fmpy master in libcosim's (Jacobi) order; see the module doc.
    start_row: also the row of t0 (the values after initialization) first."""
    crane = _Slave(crane_fmu, CRANE, crane_start, t0)
    try:
        controller = _Slave(controller_fmu, CONTROLLER, controller_start, t0)
    except BaseException:
        crane.free()
        raise
    try:
        crane_out, ctrl_cols = _columns(crane.md, controller.md)
        measured = [crane_out.index(n) for n in MEASURED]
        # fmpy's raw FMI functions on preallocated arrays (its list-converting wrappers cost
        # more than the FMUs' own get/set): the calls a compiled importer makes
        get_y, y = _buffer(crane, crane_out)
        get_u, u = _buffer(controller, COMMANDS)
        set_u, u_in = _buffer(crane, COMMANDS)
        set_m, m_in = _buffer(controller, MEASURED)
        n = int(round(duration / step))
        rows = np.empty((n, 1 + len(crane_out) + len(COMMANDS)))
        do_crane, do_controller = crane.fmu.fmi2DoStep, controller.fmu.fmi2DoStep
        get_real_c, get_real_k = crane.fmu.fmi2GetReal, controller.fmu.fmi2GetReal
        set_real_c, set_real_k = crane.fmu.fmi2SetReal, controller.fmu.fmi2SetReal
        cc, ck = crane.fmu.component, controller.fmu.component

        def transfer():
            get_real_c(cc, *get_y)                      # read every output ...
            get_real_k(ck, *get_u)
            u_in[:] = u
            m_in[:] = y[measured]
            set_real_c(cc, *set_u)                      # ... then set every input
            set_real_k(ck, *set_m)

        transfer()                                      # the initial values, as libcosim does
        first = [[t0, *y, *u]] if start_row else []
        for k in range(n):
            t = t0 + k * step
            do_crane(cc, t, step, 1)                    # step both with the inputs of t ...
            do_controller(ck, t, step, 1)
            transfer()                                  # ... then exchange the new outputs
            row = rows[k]
            row[0] = t0 + (k + 1) * step
            row[1:1 + len(y)] = y
            row[1 + len(y):] = u
    finally:
        controller.free()
        crane.free()
    names = ["time", *crane_out, *ctrl_cols]
    return np.rec.fromarrays(np.vstack([first, rows]).T if first else rows.T, names=names)


# --------------------------------------------------------------------------- libcosim

def _value_element(value):
    if isinstance(value, bool):
        return "Boolean", "true" if value else "false"
    if isinstance(value, int):
        return "Integer", str(value)
    return "Real", repr(float(value))


def write_osp(path, crane_fmu, controller_fmu, crane_start: dict, controller_start: dict,
              step: float, duration: float, t0: float = 0.0) -> Path:
    """A system structure file for the closed loop: the two FMUs (by path), every
    connection of CONNECTIONS, the given start values; fixed-step algorithm."""
    ET.register_namespace("", OSP_NS)
    q = lambda tag: f"{{{OSP_NS}}}{tag}"
    root = ET.Element(q("OspSystemStructure"), version="0.1")
    ET.SubElement(root, q("StartTime")).text = repr(float(t0))
    ET.SubElement(root, q("EndTime")).text = repr(float(t0 + duration))
    ET.SubElement(root, q("BaseStepSize")).text = repr(float(step))
    ET.SubElement(root, q("Algorithm")).text = "fixedStep"
    simulators = ET.SubElement(root, q("Simulators"))
    for name, fmu, start in ((CRANE, crane_fmu, crane_start), (CONTROLLER, controller_fmu, controller_start)):
        sim = ET.SubElement(simulators, q("Simulator"), name=name, source=str(fmu))
        if start:
            values = ET.SubElement(sim, q("InitialValues"))
            for variable, value in start.items():
                iv = ET.SubElement(values, q("InitialValue"), variable=variable)
                kind, text = _value_element(value)
                ET.SubElement(iv, q(kind), value=text)
    connections = ET.SubElement(root, q("Connections"))
    for (src, a), (dst, b) in CONNECTIONS:
        c = ET.SubElement(connections, q("VariableConnection"))
        ET.SubElement(c, q("Variable"), simulator=src, name=a)
        ET.SubElement(c, q("Variable"), simulator=dst, name=b)
    ET.indent(root, space="  ")
    path = Path(path)
    path.write_bytes(ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n")
    return path


def write_shipped() -> Path:
    SYSTEM.parent.mkdir(parents=True, exist_ok=True)
    return write_osp(SYSTEM, *SHIPPED_ARGS)


def run_libcosim(osp_file, duration: float, step: float, t0: float = 0.0) -> np.ndarray:
    """The closed loop in libcosim from a system structure file; same columns as run_fmpy."""
    from libcosimpy.CosimExecution import CosimExecution

    execution = CosimExecution.from_osp_config_file(osp_path=str(Path(osp_file).resolve()))
    return observe_libcosim(execution, duration, step, t0)


def observe_libcosim(execution, duration: float, step: float, t0: float = 0.0) -> np.ndarray:
    """Run a libcosim execution of the closed loop (from any system structure file) and
    return run_libcosim's columns: every output of the crane (in value-reference order, as
    its modelDescription lists them), the controller's commands."""
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import get_last_error_message

    crane_i = execution.slave_index_from_instance_name(CRANE)
    ctrl_i = execution.slave_index_from_instance_name(CONTROLLER)
    ref = lambda i: {v.name.decode(): v.reference for v in execution.slave_variables(i)}
    crane_vr, ctrl_vr = ref(crane_i), ref(ctrl_i)
    crane_out = [v.name.decode() for v in sorted(execution.slave_variables(crane_i), key=lambda v: v.reference)
                 if v.causality == CosimVariableCausality.OUTPUT.value]
    ctrl_cols = [f"controller.{n}" for n in COMMANDS]
    n = int(round(duration / step))
    observer = CosimObserver.create_time_series(buffer_size=n + 10)
    execution.add_observer(observer)
    series = [(crane_i, crane_vr[name]) for name in crane_out] + [(ctrl_i, ctrl_vr[c]) for c in COMMANDS]
    for i, vr in series:
        observer.start_time_series(i, vr, CosimVariableType.REAL)
    if not execution.simulate_until(target_time=round((t0 + duration) * 1e9)):
        raise RuntimeError(f"libcosim: {get_last_error_message()}")
    columns = []
    for i, vr in series:
        # libcosimpy trims the samples at step 0: steps 1..n, t0 + h .. t0 + duration
        times, _, values = observer.time_series_real_samples(i, vr, from_step=1, sample_count=n)
        columns.append(values)
    time = np.asarray(times, dtype=float) * 1e-9
    names = ["time", *crane_out, *ctrl_cols]
    return np.rec.fromarrays([time, *map(np.asarray, columns)], names=names)
