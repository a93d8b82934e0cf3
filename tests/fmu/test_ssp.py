"""The closed loop as an SSP package: valid, generated, and the same run as the OSP file.

``build_fmu.py`` writes ``closed_loop.ssp`` (SystemStructure.ssd and the two FMUs) from the
declaration the OSP file comes from (crane_scenarios.closed_loop.master: SHIPPED_FMUS, SHIPPED_ARGS,
CONNECTIONS); ``systems/closed_loop/SystemStructure.ssd`` is the same SSD with the FMUs
from ``../../dist/``. Both validate against the SSP 1.0 schema (the schema files shipped in
fmpy). The archive runs in libcosim (``CosimExecution.from_ssp_file``) and in fmpy's SSP
support (``fmpy.ssp.simulate_ssp``), and both runs equal libcosim's run of an OSP file
written for the same FMUs.
"""
from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from crane_scenarios.closed_loop import master as closed_loop
from crane_scenarios.closed_loop import ssp as closed_loop_ssp

DURATION = 10.0   # s of the shipped 45-s move: its acceleration, cruise and part of the swing
STEP = closed_loop.SHIPPED_ARGS[4]


def schema():
    import fmpy.ssp
    folder = Path(fmpy.ssp.__file__).parent / "schema"
    return etree.XMLSchema(file=str(folder / "SystemStructureDescription.xsd"))


def assert_valid(xml: bytes, what: str) -> None:
    s = schema()
    assert s.validate(etree.fromstring(xml)), f"{what}: " + "; ".join(str(e) for e in s.error_log)


@pytest.fixture(scope="module")
def archive(built_fmus) -> Path:
    path = built_fmus / closed_loop_ssp.ARCHIVE_FILENAME
    if not path.is_file():
        pytest.fail(f"build_fmu.py wrote no {path.name}", pytrace=False)
    return path


def test_the_archive_holds_a_valid_ssd_and_the_shipped_fmus(archive, built_fmus):
    """SystemStructure.ssd validates; its components are the declared FMUs (the same bytes
    as the build's), each connection of the loop is there, the start values are bound."""
    with zipfile.ZipFile(archive) as z:
        ssd = z.read("SystemStructure.ssd")
        assert_valid(ssd, "closed_loop.ssp")
        root = etree.fromstring(ssd)
        ns = {"ssd": closed_loop_ssp.SSD_NS, "ssv": closed_loop_ssp.SSV_NS}
        for component in root.iterfind(".//ssd:Component", ns):
            declared = built_fmus / closed_loop.SHIPPED_FMUS[component.get("name")]
            assert z.read(component.get("source")) == declared.read_bytes()
        connections = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
                        c.get("endConnector")) for c in root.iterfind(".//ssd:Connection", ns)}
        assert connections == {(a, x, b, y) for (a, x), (b, y) in closed_loop.CONNECTIONS}
        bound = {p.get("name"): p[0].get("value")
                 for p in root.iterfind(".//ssd:Component[@name='controller']//ssv:Parameter", ns)}
        assert bound == {k: str(v) for k, v in closed_loop.SHIPPED_ARGS[3].items()}


def test_the_shipped_ssd_is_generated_and_valid():
    """systems/closed_loop/SystemStructure.ssd is what write_shipped writes (from the same
    declaration as the OSP file beside it, which is generated too) and validates."""
    shipped = closed_loop_ssp.SYSTEM_SSD
    assert shipped.read_bytes() == closed_loop_ssp.ssd_bytes(*closed_loop.SHIPPED_ARGS)
    assert_valid(shipped.read_bytes(), str(shipped))
    sources = {c.get("name"): c.get("source") for c in etree.fromstring(shipped.read_bytes())
               .iterfind(".//{%s}Component" % closed_loop_ssp.SSD_NS)}
    osp = etree.parse(str(closed_loop.SYSTEM)).getroot()
    assert sources == {s.get("name"): s.get("source")
                       for s in osp.iterfind(".//{%s}Simulator" % closed_loop.OSP_NS)}


@pytest.fixture(scope="module")
def osp_run(built_fmus, tmp_path_factory):
    """libcosim's run of an OSP file of the shipped closed loop with the built FMUs."""
    _, _, *rest = closed_loop.SHIPPED_ARGS
    osp = closed_loop.write_osp(tmp_path_factory.mktemp("osp") / "OspSystemStructure.xml",
                                *(built_fmus / closed_loop.SHIPPED_FMUS[k] for k in ("crane", "controller")),
                                *rest)
    return closed_loop.run_libcosim(osp, DURATION, STEP)


def differences(run, reference, names) -> dict:
    """The largest difference of each signal, relative to its range in the reference (at
    least 1e-3 of its unit: an angle the move does not excite varies by 1e-48 rad)."""
    return {n: float(np.max(np.abs(run[n] - reference[n])) / max(np.ptp(reference[n]), 1e-3))
            for n in names}


def test_libcosim_runs_the_archive_as_the_osp_file(archive, osp_run):
    """The same FMUs, start values and connections: bit for bit the OSP run."""
    r = closed_loop_ssp.run_libcosim(archive, DURATION, STEP)
    np.testing.assert_array_equal(r["time"], osp_run["time"])
    assert set(closed_loop.MEASURED) <= set(r.dtype.names)
    worst = differences(r, osp_run, osp_run.dtype.names[1:])
    print(f"libcosim SSP vs OSP: largest difference {max(worst.values()):.3g} of a signal's range")
    assert max(worst.values()) == 0.0, worst


def test_fmpy_runs_the_archive_as_the_osp_file(archive, osp_run):
    """fmpy's SSP support (read_ssd, instantiate_fmu, do_step) in libcosim's order with
    its initial transfer: bit for bit the OSP run (its times are k h, libcosim's the
    difference of nanosecond counts; the core rounds both to whole nanoseconds)."""
    r = closed_loop_ssp.run_fmpy(archive, DURATION, STEP, fmpy_loop=True)
    assert len(r) == len(osp_run)
    np.testing.assert_allclose(r["time"], osp_run["time"], rtol=0, atol=1e-9)
    assert set(r.dtype.names[1:]) == set(closed_loop.MEASURED) | {f"controller.{c}" for c in closed_loop.COMMANDS}
    worst = differences(r, osp_run, r.dtype.names[1:])
    print(f"fmpy SSP vs libcosim OSP: largest difference {max(worst.values()):.3g} of a signal's range")
    assert max(worst.values()) == 0.0, worst


def _simulate_ssp_against_the_loop_without_initial_transfer(archive):
    r = closed_loop_ssp.run_fmpy(archive, DURATION, STEP)
    without = closed_loop_ssp.run_fmpy(archive, DURATION, STEP, fmpy_loop=True, initial_transfer=False)
    return differences(r, without, r.dtype.names[1:])


def test_simulate_ssp_repeats_the_loop_without_initial_transfer_bit_for_bit(archive):
    """simulate_ssp's time is t += h, the loop's k h: the same bits, as the core rounds the
    times to whole nanoseconds (docs/model.md, "Integrator"; 4.7e-8 of a range apart before)."""
    same = _simulate_ssp_against_the_loop_without_initial_transfer(archive)
    print(f"simulate_ssp vs the loop: largest difference {max(same.values()):.3g} of a range")
    assert max(same.values()) == 0.0, same


def test_fmpys_simulate_ssp_differs_only_by_the_initial_transfer(archive, osp_run):
    """fmpy.ssp.simulate_ssp as it is starts every connection at 0, not at the FMUs'
    initial outputs: in its first step the controller sees the trolleys at x = 0 m instead
    of 4 and 6.5 m and plans a move from there. That is the whole difference: the loop of
    the test above without the initial transfer repeats simulate_ssp bit for bit (its
    time is t += h, the loop's k h), and the difference to the OSP run is large (printed)."""
    r = closed_loop_ssp.run_fmpy(archive, DURATION, STEP)
    worst = differences(r, osp_run, r.dtype.names[1:])
    print("fmpy simulate_ssp vs libcosim OSP: " + ", ".join(f"{n} {w:.2g}" for n, w in worst.items()))
    assert max(worst.values()) > 1e-3
