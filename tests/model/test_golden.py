"""A committed golden result, compared output by output under its name.

tests/golden/baseline_motion.csv holds 2 s of the baseline crane (N = 3, M = 1, undeformed
start, swinging ropes) under girder and trolley accelerations at once, so that every output
moves. It was written by this file (``python tests/test_golden.py``, after a deliberate
change of the model, and reviewed), from the direct solve. A value written under the wrong
name, by the C core or any table, fails here; so does any unintended change of the physics.
"""
import re
from pathlib import Path

import numpy as np
import pytest

from crane import OUTPUT_NAMES, Parameters, simulate
from crane import native_config as config
from crane.outputs import OUTPUTS
from crane.parameters import PARAMETERS

GOLDEN = Path(__file__).with_name("golden") / "baseline_motion.csv"
PARAMS = Parameters(theta_x1=0.05, theta_x2=0.05, theta_y1=0.02, theta_y2=0.02,
                    equilibrium=False)


def accel(t):
    """m/s2: girder and both trolleys, switching at 1 s"""
    return (0.02, 0.05, 0.05) if t < 1.0 else (-0.01, -0.03, -0.03)


def run():
    return simulate(PARAMS, 2.0, 0.01, accel)


def read_golden():
    names = GOLDEN.read_text().splitlines()[0].split(",")
    data = np.loadtxt(GOLDEN, delimiter=",", skiprows=1)
    return {name: data[:, i] for i, name in enumerate(names)}


def test_every_output_equals_the_golden_result_by_name():
    golden, result = read_golden(), run()
    assert set(golden) == {"time", *OUTPUT_NAMES}
    for name in golden:
        np.testing.assert_allclose(result[name], golden[name], rtol=1e-9, atol=1e-12,
                                   err_msg=f"output {name} differs from {GOLDEN.name}")


def test_every_output_of_the_golden_run_moves():
    # a constant column could not tell two swapped outputs apart
    golden = read_golden()
    still = [n for n, v in golden.items() if np.ptp(v) == 0 and n != "constraintResidual"]
    assert not still, f"outputs that do not change in the golden run: {still}"


def test_generated_header_names_every_variable_of_the_tables():
    text = config.header_text()
    for prefix, names in (("PAR", [s.name for s in PARAMETERS]), ("OUT", OUTPUT_NAMES)):
        for i, name in enumerate(names):
            assert re.search(rf"CRANE_{prefix}_{config.identifier(name)} = {i}\b", text), name
    vrs = [s.vr for s in PARAMETERS] + [o.vr for o in OUTPUTS]
    assert len(set(vrs)) == len(vrs)


if __name__ == "__main__":
    r = run()
    names = r.dtype.names
    with GOLDEN.open("w") as f:
        f.write(",".join(names) + "\n")
        for row in r:
            f.write(",".join(repr(float(row[n])) for n in names) + "\n")
    print(GOLDEN)
