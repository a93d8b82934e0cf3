"""Speed on stiff cranes: the explicit method (DOP853, solver.method = 1) against the
automatic choice (solver.method = 0), side by side in one process, and the stiff method
(solver.method = 2) where the automatic choice is the explicit one. Prints numbers; asserts
nothing.

Seven cranes, 60 s simulated at 10-ms communication steps by the direct solve
(crane.simulate, the same C core as the FMUs): the paper's baseline and its stiff validation
crane, an industrial crane at N, M = 3, 1 and 7, 3, and the lab crane with a steel rope
(EA = 1e9 N) at M = 1 and 3. A run that would take longer than --budget seconds of wall time
is stopped there and its real-time factor measured over the part it ran.

The industrial crane (docs/performance.md, "Stiff cranes"): a 25 m span, EI = 4e9 N m2, 10-m ropes
of EA = 2e7 N and 20 t payload; the rest chosen here as plausible for such a crane: girder
500 kg/m, trolleys 2 t each at 9.5 and 15.5 m, rope 1.6 kg/m (a 20-mm wire rope), lugs 6 m
apart, cargo an 8-m beam (J = m (8 m)^2 / 12), girder travel 0 -> 0.5 m/s in 4 s, cruise,
back to 0 over 30-34 s, from equilibrium; undamped, and once more with the
structural damping of a welded steel girder (girder.zeta = 0.02) and a wire rope
(rope.zeta = 0.05), an extra row.

    python benchmarks/bench_stiff.py [--budget SECONDS] [--only NAME] [--dt SECONDS]
                                     [--repeat R] [--results FILE]

Then modes.dampAbove on the undamped 7-mode industrial crane against the full model, and the
industrial crane at every N <= 7, M <= 3 without and with it (without --only).

--dt sets the communication step (default 10 ms; the drives keep their 10-ms corners); each
run is repeated --repeat times, the runs of one row taking turns, and the fastest counts. The tables are printed and appended,
with machine, date and load, to --results (default benchmarks/results/bench_stiff.txt).
"""
from record import Recorder  # first: it notes the load before the benchmark
import argparse
import datetime
import os
import platform
import time
from pathlib import Path

import numpy as np

from crane import OUTPUT_NAMES, CraneModel, Equations, Parameters
from crane.profiles import AdamsSteps, Trapezoid, step_accelerations

T_END, DT = 60.0, 0.01
SWINGS = ("rope1.thetaX", "rope1.thetaY", "rope2.thetaX", "rope2.thetaY")
DEFLECTIONS = ("girder.w1", "girder.w2", "girder.wMid", "girder.v1", "girder.v2", "girder.vMid")
TRAVEL = Parameters(theta_x1=0.05, theta_x2=0.05)
PAPER_DRIVE = Trapezoid(0.133, 0, 15, 45, 60)
INDUSTRIAL = Parameters(L=25.0, mu=500.0, EI_w=4e9, EI_v=4e9, m1=2000.0, m2=2000.0,
                        X1_0=9.5, X2_0=15.5, l1=10.0, l2=10.0, mu_r=1.6, EA1=2e7, EA2=2e7,
                        mp=20000.0, d=6.0, J=20000.0 * 8.0**2 / 12)
INDUSTRIAL_DRIVE = Trapezoid(0.5, 0, 4, 30, 34)
STEEL = TRAVEL.replace(EA1=1e9, EA2=1e9)

CRANES = {
    "paper baseline, equilibrium start": (TRAVEL, PAPER_DRIVE),
    "paper stiff validation crane": (TRAVEL.replace(EI_w=4.5e5, EI_v=4.5e5, EA1=2.8e5, EA2=2.8e5),
                                     AdamsSteps(((0, 0, 15, 0.133), (45, 0, 60, -0.133)))),
    "industrial crane": (INDUSTRIAL, INDUSTRIAL_DRIVE),
    "industrial crane, N = 7, M = 3": (INDUSTRIAL.replace(n_girder=7, n_rope=3), INDUSTRIAL_DRIVE),
    "industrial, damped, N = 7, M = 3": (INDUSTRIAL.replace(n_girder=7, n_rope=3, zeta_girder=0.02,
                                                            zeta_rope=0.05), INDUSTRIAL_DRIVE),
    "lab crane, steel rope": (STEEL, PAPER_DRIVE),
    "lab crane, steel rope, M = 3": (STEEL.replace(n_rope=3), PAPER_DRIVE),
}
# modes.dampAbove (README, "Options that change the model") on the undamped 7-mode industrial
# crane: 10 Hz keeps every mode below (girder modes 1 at 5.7 Hz, bounces, swings), 5 Hz damps
# the girder's first modes too
OPTIONS = {f"industrial, N = 7, M = 3, dampAbove {f:g} Hz": ("industrial crane, N = 7, M = 3", f)
           for f in (10.0, 5.0)}


def turns(configs: dict, drive, budget, dt=DT, repeat=1, record=False) -> dict:
    """{name: (simulated seconds, wall seconds, model, outputs every step)}: the fastest of
    repeat 60-s runs of each of configs (name: Parameters) at communication step dt, the
    configs taking turns in every repetition so that a change of the machine's speed reaches
    them alike (it changes by 30 % within seconds here). A run is stopped after budget s of
    wall time, and then not repeated; outputs are recorded only with record."""
    best = {}
    for _ in range(repeat):
        for name, params in configs.items():
            if name in best and best[name][0] < T_END - 1e-9:
                continue
            result = _run_once(params, drive, budget, dt, record)
            if name not in best or result[1] < best[name][1]:
                best[name] = result
    return best


def run(params, drive, budget, dt=DT, repeat=1):
    """(simulated seconds, wall seconds, model) of the fastest of repeat runs of one crane."""
    return turns({"": params}, drive, budget, dt, repeat)[""][:3]


def _run_once(params, drive, budget, dt, record):
    accel = step_accelerations(DT, girder=drive)
    model = CraneModel(params)
    steps = int(round(T_END / dt))
    rows = np.empty((steps, len(OUTPUT_NAMES)))
    start = time.perf_counter()
    for i in range(steps):
        model.advance((i + 1) * dt, accel(i * dt))
        if record:
            model.outputs_into(rows[i])
        if time.perf_counter() - start > budget:
            break
    return model.t, time.perf_counter() - start, model, rows


def grid_rows(args):
    """The industrial crane, undamped, at every N <= 7, M <= 3 by the automatic choice: x real
    time, without and with modes.dampAbove = 5 Hz (rows N, columns M)."""
    p, drive = CRANES["industrial crane"]
    lines, rows = [], []
    for f in (0.0, 5.0):
        for n_girder in range(1, 8):
            rts = [run(p.replace(n_girder=n_girder, n_rope=m, damp_above=f), drive, args.budget,
                       args.dt, repeat=args.repeat) for m in (1, 2, 3)]
            cells = [f"{t / w:.3g}" for t, w, _ in rts]
            lines.append(f"{'off' if f == 0 else f'{f:g} Hz':>15s} {n_girder:>3d} " + " ".join(f"{c:>8s}" for c in cells))
            print(lines[-1])
            rows.append(["off" if f == 0 else f"{f:g} Hz", n_girder, *cells])
    return lines, rows


def option_rows(args):
    """modes.dampAbove against the full model, both by the automatic choice, in one process:
    speed, and the largest differences over 60 s in the swing angles (rad) and in the girder
    deflections (relative to their range in the full model)."""
    lines, rows = [], []
    for name, (crane, f) in OPTIONS.items():
        p, drive = CRANES[crane]
        best = turns({"full": p, "option": p.replace(damp_above=f)}, drive, 1e9, args.dt,
                     args.repeat, record=True)
        (t_full, wall_full, _, full), (t_opt, wall_opt, model, got) = best["full"], best["option"]
        ix = [OUTPUT_NAMES.index(k) for k in SWINGS]
        swing = np.abs(got[:, ix] - full[:, ix]).max()
        ix = [OUTPUT_NAMES.index(k) for k in DEFLECTIONS]
        defl = (np.abs(got[:, ix] - full[:, ix]).max(axis=0) / np.ptp(full[:, ix], axis=0)).max()
        solver = model.equations.solver()
        lines.append(f"{name:42s} {solver['damped']:>3d} from {solver['damped_from']:7.3g} Hz "
                     f"{t_full / wall_full:9.3g} {t_opt / wall_opt:9.3g} {swing:12.2g} {defl:12.2g}")
        print(lines[-1])
        rows.append([name, solver["damped"], f"{solver['damped_from']:.3g}",
                     f"{t_full / wall_full:.3g}", f"{t_opt / wall_opt:.3g}", f"{swing:.2g}",
                     f"{defl:.2g}"])
    return lines, rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=float, default=20.0,
                        help="wall seconds per run before it is stopped (default 20)")
    parser.add_argument("--only", help="run only the cranes whose name contains this")
    parser.add_argument("--dt", type=float, default=DT, help="communication step (s)")
    parser.add_argument("--repeat", type=int, default=3,
                        help="runs of each crane; the fastest counts (default 3)")
    parser.add_argument("--results", type=Path,
                        default=Path(__file__).resolve().parent / "results" / "bench_stiff.txt")
    args = parser.parse_args()
    rec, rows = Recorder("bench_stiff", "The explicit method against the automatic choice on stiff cranes"), []
    load = os.getloadavg()
    lines = [f"bench_stiff {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
             f"{platform.node()} ({platform.machine()}, {os.cpu_count()} cores), load "
             f"{load[0]:.2f} at the start; communication step {args.dt * 1e3:g} ms",
             f"{'crane':34s} {'N,M':>5s} {'|l|max 1/s':>11s} {'auto picks':>10s} "
             f"{'explicit x rt':>14s} {'auto x rt':>10s} {'speed-up':>9s} {'stiff x rt':>11s}"]
    print("\n".join(lines))
    for name, (p, drive) in CRANES.items():
        if args.only and args.only not in name:
            continue
        solver = Equations(p).solver()
        method, omega = solver["method"], solver["omega_max"]
        configs = {"explicit": p.replace(solver_method=1, max_steps=10**9),
                   "auto": p.replace(solver_method=0)}
        if method == "explicit":
            configs["stiff"] = p.replace(solver_method=2)
        best = turns(configs, drive, args.budget, args.dt, args.repeat)
        (t_exp, wall_exp, _, _), (t_auto, wall_auto, _, _) = best["explicit"], best["auto"]
        rt_exp, rt_auto = t_exp / wall_exp, t_auto / wall_auto
        stiff = f"{best['stiff'][0] / best['stiff'][1]:.3g}" if "stiff" in best else "(auto)"
        partial = "" if t_exp >= T_END - 1e-9 else f" ({t_exp:.3g} s)"
        lines.append(f"{name:34s} {p.n_girder:>2d},{p.n_rope:<2d} {omega:11.4g} "
                     f"{method:>10s} {rt_exp:10.3g}{partial:4s} {rt_auto:10.3g} {rt_auto / rt_exp:9.3g} "
                     f"{stiff:>11s}")
        print(lines[-1])
        rows.append([name, f"{p.n_girder}, {p.n_rope}", round(omega), method,
                     f"{rt_exp:.3g}{partial}", f"{rt_auto:.3g}", f"{rt_auto / rt_exp:.3g}", stiff])
    lines.append(f"load {os.getloadavg()[0]:.2f} at the end. |l|max: the highest eigenvalue the "
                 "core estimates; x rt: simulated seconds per wall second (60 s, direct solve); "
                 "(t s): the explicit run was stopped after --budget seconds of wall time at t; "
                 "stiff: solver.method = 2, where the automatic choice is the explicit method")
    print(lines[-1])
    option_lines, option_table = [], []
    if not args.only:
        head = (f"{'modes.dampAbove':42s} {'damped modes':>16s} {'full x rt':>9s} {'x rt':>9s} "
                f"{'swing diff':>12s} {'defl. diff':>12s}")
        print(head)
        option_lines, option_table = option_rows(args)
        option_lines = [head, *option_lines, "swing diff: the largest difference from the full "
                        "model in the swing angles (rad); defl. diff: in the girder deflections, "
                        "over their range in the full model; both over 60 s, both at the default "
                        "tolerances"]
        print(option_lines[-1])
    lines += option_lines
    grid_lines, grid_table = [], []
    if not args.only:
        head = f"{'modes.dampAbove':>15s} {'N':>3s} {'M = 1':>8s} {'M = 2':>8s} {'M = 3':>8s}"
        print("industrial crane, undamped, x real time by N and M (automatic choice)\n" + head)
        grid_lines, grid_table = grid_rows(args)
        grid_lines = ["industrial crane, undamped, x real time by N and M (automatic choice)", head,
                      *grid_lines]
    lines += grid_lines
    args.results.parent.mkdir(parents=True, exist_ok=True)
    with args.results.open("a") as f:
        f.write("\n".join(lines) + "\n\n")
    rec.table(f"60 s simulated at {args.dt * 1e3:g}-ms steps, direct solve; x real time = simulated "
              "seconds per wall second", ["crane", "N, M", "|lambda|max (1/s)", "automatic choice",
                                          "explicit x real time", "automatic x real time", "speed-up",
                                          "solver.method = 2 x real time"], rows,
              f"(t s): the explicit run was stopped after --budget = {args.budget:g} s of wall "
              "time at t; (auto): the automatic choice is the stiff method already.")
    if option_table:
        rec.table("modes.dampAbove on the undamped 7-mode industrial crane against the full "
                  "model, same run, automatic choice", ["crane", "damped modes", "lowest (Hz)",
                                                       "full model x real time",
                                                       "with the option x real time",
                                                       "swing difference (rad)",
                                                       "deflection difference / range"],
                  option_table, "Differences over 60 s at the default tolerances; the full "
                  "model's own integration error is about 1e-4 of the deflection's range.")
    if grid_table:
        rec.table("The industrial crane, undamped, at every N <= 7 and M <= 3: x real time "
                  "(automatic choice, 60 s)", ["modes.dampAbove", "N", "M = 1", "M = 2", "M = 3"],
                  grid_table, "5 Hz is below the girder's first modes: their vibration is "
                  "damped too (see the table above for what that changes).")
    rec.write()


if __name__ == "__main__":
    main()
