"""Speed of the model core's direct solve. Prints numbers; asserts nothing.

Runs the 60-s baseline girder-travel case (case 1 middle variant) from equilibrium and
from the undeformed start, and the stiff validation crane (l = 3.5 m), at 10 ms output
steps, and reports wall time, simulated seconds per wall second and the cost of one
evaluation of the equations of motion.
"""
from record import Recorder  # first: it notes the load before the benchmark
import subprocess
import tempfile
import time
from pathlib import Path

from crane import CraneModel, Parameters, native_build, simulate, toolchain
from crane import native_config as config
from crane.profiles import AdamsSteps, Trapezoid, step_accelerations

TRAVEL = Parameters(theta_x1=0.05, theta_x2=0.05)
RUNS = {
    "baseline, equilibrium start": (TRAVEL, Trapezoid(0.133, 0, 15, 45, 60)),
    "baseline, undeformed start": (TRAVEL.replace(equilibrium=False), Trapezoid(0.133, 0, 15, 45, 60)),
    "stiff validation, l = 3.5 m": (TRAVEL.replace(EI_w=4.5e5, EI_v=4.5e5, EA1=2.8e5, EA2=2.8e5),
                                    AdamsSteps(((0, 0, 15, 0.133), (45, 0, 60, -0.133)))),
}


def best_of(f, repeat=3):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def evaluation_cost(N, M, count=100_000):
    """Seconds per evaluation of q'' and lambda (kinematics, mass matrix, forces, constraint,
    the mass matrix's solve), timed inside C by eval_timer.c built with the core's sources."""
    with tempfile.TemporaryDirectory() as tmp:
        config.write(tmp)
        exe = Path(tmp) / "eval_timer"
        toolchain.compile_executable(native_build.host_target(),
                                     [Path(__file__).with_name("eval_timer.c"), *native_build.CORE_SOURCES],
                                     [tmp, native_build.CORE_DIR], exe, native_build.CFLAGS_PORTABLE)
        out = subprocess.run([str(exe), str(N), str(M), str(count)], check=True,
                             capture_output=True, text=True).stdout
    return float(out) * 1e-6


def main():
    rec = Recorder("bench_core", "The model core's direct solve (crane.simulate), best of 3")
    rows, costs = [], []
    print(f"{'run':32s} {'wall (s)':>9s} {'x real time':>12s} {'evals':>8s} {'us/eval*':>9s}")
    for name, (p, drive) in RUNS.items():
        accel = step_accelerations(0.01, girder=drive)
        wall = best_of(lambda: simulate(p, 60.0, 0.01, accel))
        m = CraneModel(p)
        for i in range(6000):
            m.advance((i + 1) * 0.01, accel(i * 0.01))
        nfev = m.stats["nfev"]
        print(f"{name:32s} {wall:9.3f} {60 / wall:12.0f} {nfev:8d} {wall / nfev * 1e6:9.2f}")
        rows.append([name, round(wall, 3), round(60 / wall), nfev, round(wall / nfev * 1e6, 2)])
    print("* wall time per evaluation, integrator and Python loop included")
    for N, M in ((3, 1), (7, 3), (10, 10)):
        cost = evaluation_cost(N, M)
        print(f"one evaluation of the equations, N = {N:2d}, M = {M:2d} "
              f"(n = {2 * N + 2 * M + 4:2d}): {cost * 1e6:.2f} us")
        costs.append([N, M, 2 * N + 2 * M + 4, round(cost * 1e6, 2)])
    rec.table("60 s simulated at 10-ms communication steps", ["run", "wall (s)", "x real time",
              "evaluations", "wall per evaluation (us)"], rows,
              "Wall per evaluation includes the integrator and the Python loop.")
    rec.table("One evaluation of the equations of motion (kinematics, mass matrix, forces, "
              "constraint, the mass matrix's solve), timed in C", ["N", "M", "n", "us"], costs)
    rec.write()


if __name__ == "__main__":
    main()
