"""The closed loop as an SSP 1.0 package, beside the OSP file, from the same declaration.

The Open Simulation Platform's demo cases ship a system both ways: ``OspSystemStructure.xml``
for libcosim and a System Structure Definition (``SystemStructure.ssd``, SSP 1.0) for any SSP
importer. Both are written from one declaration in :mod:`crane_scenarios.closed_loop.master`: the
FMUs (``SHIPPED_FMUS``: their file names under ``dist/``, one line to switch an FMU), the
connections (``CONNECTIONS``) and the start values, step and duration (``SHIPPED_ARGS``).

- :func:`write_ssd`: the SSD of a closed loop (the arguments of ``closed_loop.write_osp``):
  a system of two components, each with a connector per connected variable, the start
  values as inline ``ssv`` parameter sets of the components' parameter bindings, a
  connection per ``CONNECTIONS`` entry, a ``DefaultExperiment``. SSP 1.0 has no step size:
  libcosim takes it as an argument (``from_ssp_file(..., step_size)``), fmpy as well.
- :func:`write_archive`: the ``.ssp`` archive (``SystemStructure.ssd`` and the FMUs under
  ``resources/``), written by ``build_fmu.py`` into its output folder as ``closed_loop.ssp``
  after ``crane_build`` has built the FMUs (the build package may not import the studies).
- ``systems/closed_loop/SystemStructure.ssd``: the shipped SSD, FMUs from ``../../dist/``
  like the OSP file beside it (:func:`write_shipped`).
- :func:`run_libcosim` and :func:`run_fmpy`: the closed loop from an SSD or archive in
  libcosim (the columns of ``closed_loop.run_libcosim``) and in fmpy's SSP support (the
  connected variables only: fmpy records connectors, not every output).
"""
from __future__ import annotations

import os
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

from . import master as closed_loop
from .master import CONNECTIONS, CONTROLLER, CRANE

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
SSD_FILENAME = "SystemStructure.ssd"
SYSTEM_SSD = closed_loop.SYSTEM.parent / SSD_FILENAME
ARCHIVE_FILENAME = "closed_loop.ssp"
FMU_MIME = "application/x-fmu-sharedlibrary"


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def _connectors(name: str):
    """(variable, kind) of every connection end at component name, in CONNECTIONS order."""
    ends = []
    for (src, a), (dst, b) in CONNECTIONS:
        if src == name:
            ends.append((a, "output"))
        if dst == name:
            ends.append((b, "input"))
    return ends


def _parameter_set(parent, name: str, values: dict) -> None:
    """An inline ssv:ParameterSet of these start values (Integer, Boolean or Real)."""
    binding = ET.SubElement(ET.SubElement(parent, _q(SSD_NS, "ParameterBindings")),
                            _q(SSD_NS, "ParameterBinding"))
    pset = ET.SubElement(ET.SubElement(binding, _q(SSD_NS, "ParameterValues")),
                         _q(SSV_NS, "ParameterSet"), version="1.0", name=f"{name}.start")
    parameters = ET.SubElement(pset, _q(SSV_NS, "Parameters"))
    for variable, value in values.items():
        p = ET.SubElement(parameters, _q(SSV_NS, "Parameter"), name=variable)
        kind, text = closed_loop._value_element(value)
        ET.SubElement(p, _q(SSV_NS, kind), value=text)


def ssd_bytes(crane_fmu, controller_fmu, crane_start: dict, controller_start: dict,
              step: float, duration: float, t0: float = 0.0, name: str = "closed_loop") -> bytes:
    """The SSD of the closed loop (see the module doc); FMU sources as given (URIs relative
    to the SSD). step is not written (SSP 1.0 has no place for it): the importer's."""
    del step
    for prefix, ns in (("ssd", SSD_NS), ("ssc", SSC_NS), ("ssv", SSV_NS)):
        ET.register_namespace(prefix, ns)
    root = ET.Element(_q(SSD_NS, "SystemStructureDescription"), version="1.0", name=name,
                      generationTool="crane_scenarios.closed_loop.ssp")
    system = ET.SubElement(root, _q(SSD_NS, "System"), name=name)
    elements = ET.SubElement(system, _q(SSD_NS, "Elements"))
    for component, fmu, start in ((CRANE, crane_fmu, crane_start),
                                  (CONTROLLER, controller_fmu, controller_start)):
        c = ET.SubElement(elements, _q(SSD_NS, "Component"), name=component, type=FMU_MIME,
                          source=Path(fmu).as_posix())
        connectors = ET.SubElement(c, _q(SSD_NS, "Connectors"))
        for variable, kind in _connectors(component):
            connector = ET.SubElement(connectors, _q(SSD_NS, "Connector"), name=variable, kind=kind)
            ET.SubElement(connector, _q(SSC_NS, "Real"))
        if start:
            _parameter_set(c, component, start)
    connections = ET.SubElement(system, _q(SSD_NS, "Connections"))
    for (src, a), (dst, b) in CONNECTIONS:
        ET.SubElement(connections, _q(SSD_NS, "Connection"), startElement=src, startConnector=a,
                      endElement=dst, endConnector=b)
    ET.SubElement(root, _q(SSD_NS, "DefaultExperiment"), startTime=repr(float(t0)),
                  stopTime=repr(float(t0 + duration)))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def write_ssd(path, crane_fmu, controller_fmu, crane_start: dict, controller_start: dict,
              step: float, duration: float, t0: float = 0.0) -> Path:
    """The SSD file (arguments of closed_loop.write_osp)."""
    path = Path(path)
    path.write_bytes(ssd_bytes(crane_fmu, controller_fmu, crane_start, controller_start, step,
                               duration, t0))
    return path


def write_archive(path, crane_fmu, controller_fmu, crane_start: dict, controller_start: dict,
                  step: float, duration: float, t0: float = 0.0) -> Path:
    """The .ssp archive: SystemStructure.ssd with the two FMUs (files on this machine)
    copied under resources/ (by their file names); fixed timestamps, written atomically."""
    path = Path(path)
    sources = {CRANE: Path(crane_fmu), CONTROLLER: Path(controller_fmu)}
    if sources[CRANE].name == sources[CONTROLLER].name:
        raise ValueError(f"the two FMUs have the same file name {sources[CRANE].name}")
    inside = {k: f"resources/{p.name}" for k, p in sources.items()}
    ssd = ssd_bytes(inside[CRANE], inside[CONTROLLER], crane_start, controller_start, step,
                    duration, t0)
    partial = path.with_name(f".{path.name}.partial")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in ((SSD_FILENAME, ssd), *((inside[k], sources[k].read_bytes()) for k in sources)):
            info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
            info.external_attr = 0o644 << 16
            z.writestr(info, data, compress_type=zipfile.ZIP_DEFLATED)
    os.replace(partial, path)
    return path


def shipped_archive(dist: Path) -> Path:
    """The shipped closed loop as dist/closed_loop.ssp, from the FMUs built into dist."""
    dist = Path(dist)
    crane_fmu, controller_fmu, *rest = closed_loop.SHIPPED_ARGS
    return write_archive(dist / ARCHIVE_FILENAME, dist / closed_loop.SHIPPED_FMUS[CRANE],
                         dist / closed_loop.SHIPPED_FMUS[CONTROLLER], *rest)


def write_shipped() -> Path:
    """systems/closed_loop/SystemStructure.ssd (FMUs from ../../dist/, as the OSP file)."""
    SYSTEM_SSD.parent.mkdir(parents=True, exist_ok=True)
    return write_ssd(SYSTEM_SSD, *closed_loop.SHIPPED_ARGS)


# --------------------------------------------------------------------------- running

def run_libcosim(ssp_path, duration: float, step: float, t0: float = 0.0) -> np.ndarray:
    """The closed loop in libcosim from an SSD file or .ssp archive
    (``CosimExecution.from_ssp_file``, fixed step); columns as closed_loop.run_libcosim."""
    from libcosimpy.CosimExecution import CosimExecution

    execution = CosimExecution.from_ssp_file(ssp_path=str(Path(ssp_path).resolve()),
                                             step_size=round(step * 1e9))
    return closed_loop.observe_libcosim(execution, duration, step, t0)


def _start_values(ssd):
    """The SSD's start values as one fmpy ParameterSet, named component.variable: fmpy reads
    the parameter bindings but applies only a parameter set it is given."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, find_components

    given = ParameterSet(name="start values of the SSD")
    for component in find_components(ssd.system):
        for binding in component.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    given.parameters.append(Parameter(name=f"{component.name}.{p.name}",
                                                      type=p.type, value=p.value))
    return given


def _fmpy_loop(archive, n: int, step: float, t0: float, initial_transfer: bool = True):
    """fmpy's SSP master (its read_ssd, instantiate_fmu, do_step, free_fmu) in
    ``simulate_ssp``'s order, plus (initial_transfer) the transfer of the initial outputs
    that libcosim makes after initialization: rows (time after step k, connector values)."""
    import shutil

    from fmpy import extract
    from fmpy.ssp.simulation import (add_path, do_step, find_components, find_connectors,
                                     free_fmu, get_connections, get_value, instantiate_fmu)
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(archive))
    add_path(ssd.system)
    components, connectors = find_components(ssd.system), find_connectors(ssd.system)
    connections = get_connections(ssd.system)
    unzipped = extract(str(archive))
    try:
        for c in connectors:
            c.value = 0.0
        started = []
        for component in components:
            instantiate_fmu(component, unzipped, t0, t0 + n * step, _start_values(ssd))
            started.append(component)
        for component in components if initial_transfer else ():   # as libcosim does
            for c in component.connectors:
                if c.kind == "output":
                    c.value = get_value(component, c.name)
        for a, b in connections if initial_transfer else ():
            b.value = a.value
        rows = []
        for k in range(n):
            for component in components:
                do_step(component, t0 + k * step, step)
            for a, b in connections:
                b.value = a.value
            rows.append((t0 + (k + 1) * step, {c.path: c.value for c in connectors}))
    finally:
        for component in started:
            free_fmu(component)
        shutil.rmtree(unzipped, ignore_errors=True)
    return rows


def run_fmpy(archive, duration: float, step: float, t0: float = 0.0,
             fmpy_loop: bool = False, initial_transfer: bool = True) -> np.ndarray:
    """The closed loop in fmpy's SSP support (FMI 2.0 FMUs only) from an .ssp archive, with
    the archive's start values: the connected variables (fmpy records connectors, not every
    output), named as in closed_loop.run_libcosim, rows t0 + h .. t0 + duration.

    fmpy_loop=False: ``fmpy.ssp.simulate_ssp`` itself. It starts every connection at 0 (no
    transfer after initialization), so in the first step the controller sees a crane at
    the origin (the anti-sway controller then plans its move from x = 0: the trolleys
    travel ~2.9 m), and the run differs from libcosim's from there on. fmpy_loop=True: the
    same fmpy SSP machinery stepped in the same order, with the initial transfer libcosim
    makes (see _fmpy_loop; initial_transfer=False: simulate_ssp's calls): the OSP run's
    sequence of FMI calls."""
    n = int(round(duration / step))
    if fmpy_loop:
        rows = _fmpy_loop(archive, n, step, t0, initial_transfer)
        times = np.array([t for t, _ in rows])
        values = lambda path: np.array([v[path] for _, v in rows])
    else:
        from fmpy.ssp.simulation import simulate_ssp
        from fmpy.ssp.ssd import read_ssd

        # fmpy's loop adds step to the time until stop: a stop half a step early ends at n
        result = simulate_ssp(str(archive), start_time=t0, stop_time=t0 + (n - 0.5) * step,
                              step_size=step, parameter_set=_start_values(read_ssd(str(archive))))
        times = result["time"] + step   # fmpy's row k holds the values after step k
        values = lambda path: result[path]
    columns = {"time": times}
    for name, kind in _connectors(CRANE):
        if kind == "output":
            columns[name] = values(f"{CRANE}.{name}")
    for name in closed_loop.COMMANDS:
        columns[f"controller.{name}"] = values(f"{CONTROLLER}.{name}")
    return np.rec.fromarrays(list(columns.values()), names=list(columns))
