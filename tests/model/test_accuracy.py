"""Default solver settings against far tighter ones, for every case of the paper (README, "Parameters and cases")."""
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from crane import Parameters, simulate
from crane.profiles import AdamsSteps, Trapezoid, step_accelerations

ANGLES = ("rope1.thetaX", "rope1.thetaY", "rope2.thetaX", "rope2.thetaY")
MU_L = 0.4 * 10.5
TRAVEL = dict(X1_0=4.0, X2_0=6.5, theta_x1=0.05, theta_x2=0.05, equilibrium=False)
TRAVERSE = dict(X1_0=1.0, X2_0=3.5, theta_y1=0.05, theta_y2=0.05, equilibrium=False)
EA = [dict(EA1=v, EA2=v) for v in (2.8e4, 2.8e3, 2.8e2)]
EI = [dict(EI_w=v, EI_v=v) for v in (4.5e4, 4.5e3, 1.5e3)]
MP = [dict(mp=r * MU_L, J=r * MU_L * 3.0**2 / 12) for r in (0.10, 0.25, 0.50)]
VALIDATION = [dict(TRAVEL, equilibrium=True, EI_w=4.5e5, EI_v=4.5e5, EA1=2.8e5, EA2=2.8e5,
                   l1=lp * 10.5, l2=lp * 10.5) for lp in (1 / 3, 1 / 2, 1)]
CASES = ([("travel", dict(TRAVEL, **v)) for v in EA + EI + MP]
         + [("traverse", dict(TRAVERSE, **v)) for v in EA + EI + MP]
         + [("validation", v) for v in VALIDATION])
TRAPEZOID = Trapezoid(0.133, 0.0, 15.0, 45.0, 60.0)
ADAMS = AdamsSteps(((0.0, 0.0, 15.0, 0.133), (45.0, 0.0, 60.0, -0.133)))


def worst_angle_error(case):
    motion, changes = case
    dt = 0.01
    drive = {"travel": dict(girder=TRAPEZOID), "validation": dict(girder=ADAMS),
             "traverse": dict(trolley1=TRAPEZOID, trolley2=TRAPEZOID)}[motion]
    accel = step_accelerations(dt, **drive)
    p = Parameters(**changes)
    default = simulate(p, 60.0, dt, accel)
    tight = simulate(p, 60.0, dt, accel, rtol=1e-10, atol=1e-12)
    return max(np.max(np.abs(default[a] - tight[a])) for a in ANGLES)


def test_default_settings_accurate_to_1e6_rad_in_every_case():
    with ProcessPoolExecutor(2) as pool:
        errors = list(pool.map(worst_angle_error, CASES))
    assert len(errors) == 21
    assert max(errors) < 1e-6, dict(zip(range(len(CASES)), errors))
