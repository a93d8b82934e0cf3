"""Parameter sweeps on Dask, and the industrial crane.

Every sweep here runs the industrial crane (scenarios/industrial.toml) for a few seconds per
run: a LocalCluster of two worker processes against the serial in-process run, a separate
cluster of `dask scheduler` and two `dask worker` processes in their own folder through
`--scheduler`, a failing variant, a resumed sweep after a real kill of the client, and a
refused changed sweep. The industrial crane itself: its equilibrium sag against the beam
formula and its full scenario through the FMU.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import psutil
import pytest
from support.cranes import two_load_deflection

from crane.parameters import Parameters
from crane_scenarios.paper import runner
from crane_scenarios.common.scenario import ScenarioError, load
from crane_scenarios.sweeps.api import SweepError, sweep
from crane_scenarios.sweeps.file import load_sweep
from crane_scenarios.sweeps.metrics import METRICS

from support import ROOT  # noqa: E402
INDUSTRIAL = ROOT / "scenarios" / "industrial.toml"
PAYLOAD_J = "5.333333333333333"   # J = m (8 m)^2 / 12
KEYS = ["run", "payload", "rope_length", *METRICS, "status", "error"]


def sweep_file(folder: Path, payloads, lengths, duration=3.0, name="grid") -> Path:
    path = folder / f"{name}.toml"
    path.write_text(f"""
[sweep]
title = "test grid"
scenario = "{INDUSTRIAL.as_posix()}"
duration = {duration}

[[quantity]]
name = "payload"
unit = "kg"
parameters = {{ "cargo.m" = 1.0, "cargo.J" = {PAYLOAD_J} }}
values = {list(map(float, payloads))}

[[quantity]]
name = "rope_length"
parameters = ["rope1.l", "rope2.l"]
values = {list(map(float, lengths))}
""")
    return path


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    return sweep_file(tmp_path_factory.mktemp("grid"), [1.0e4, 3.0e4], [4.0, 8.0, 12.0])


@pytest.fixture(scope="module")
def serial(grid, crane_fmu):
    """The 2 x 3 grid run serially in this process (no Dask)."""
    return sweep(grid, workers=0, fmu=crane_fmu)


def test_serial_grid_is_complete_and_plausible(serial):
    assert list(serial["run"]) == list(range(6))
    assert (serial["status"] == "ok").all(), serial["error"].tolist()
    assert serial[list(METRICS)].drop(columns=["bounce_period", "swing_period"]).notna().all().all()
    # 3 s leave less than two periods (4-7 s) of free swing: no swing period to measure
    assert serial["swing_period"].isna().all()
    # tension grows with the payload: each rope carries about half the load and its own weight
    for m, part in serial.groupby("payload"):
        assert part["tension_max"].min() > 0.5 * m * 9.81
    assert (serial["constraint_residual_max"] < 1e-9).all()
    # the girder accelerates at 0.25 m/s2 from rest: the swing reaches about 2 a/g
    assert serial["swing1_max"].between(0.8 * 0.5 / 9.81, 1.2 * 0.5 / 9.81).all()


def test_local_cluster_of_two_workers_equals_serial(grid, crane_fmu, serial):
    parallel = sweep(grid, workers=2, fmu=crane_fmu)
    pd.testing.assert_frame_equal(parallel[KEYS], serial[KEYS], check_exact=True)
    assert set(parallel["fmu_guid"]) == set(serial["fmu_guid"])
    pids = {int(w.rsplit(":", 1)[1]) for w in parallel["worker"]}
    assert os.getpid() not in pids and 1 <= len(pids) <= 2


@pytest.mark.parametrize("which", ["standalone_fmu", "fmi3_fmu"])
def test_standalone_fmus_give_the_same_metrics(grid, serial, which, request):
    """The C FMUs (no Python at run time, FMI 2.0 and 3.0) through the same sweep: the same
    core, so the same metrics up to the last bits; identified by their own GUID."""
    fmu = request.getfixturevalue(which)
    df = sweep(grid, workers=0, fmu=fmu)
    assert (df["status"] == "ok").all(), df["error"].tolist()
    m = list(METRICS)
    np.testing.assert_allclose(df[m].to_numpy(float), serial[m].to_numpy(float), rtol=1e-9,
                               atol=1e-15)
    assert set(df["fmu_guid"]).isdisjoint(serial["fmu_guid"])


# --------------------------------------------------------------------------- a real cluster

def _start(args, cwd, log):
    return subprocess.Popen(args, cwd=cwd, stdout=log, stderr=subprocess.STDOUT,
                            env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})


@pytest.fixture
def dask_cluster(tmp_path):
    """`dask scheduler` and two `dask worker` processes on 127.0.0.1, each in a folder of its
    own without dist/ or a checkout; stopped at the end."""
    dask = str(Path(sys.executable).parent / "dask")
    home = tmp_path / "cluster"
    home.mkdir()
    sched_file = home / "scheduler.json"
    procs = []
    with open(home / "scheduler.log", "w") as log:
        procs.append(_start([dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                             "--no-dashboard", "--scheduler-file", str(sched_file)], home, log))
    try:
        deadline = time.monotonic() + 60
        while not sched_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        for k in (1, 2):
            wdir = home / f"worker{k}"
            wdir.mkdir()
            with open(wdir / "worker.log", "w") as log:
                procs.append(_start([dask, "worker", address, "--nthreads", "1", "--no-nanny",
                                     "--no-dashboard", "--local-directory", str(wdir)], wdir, log))
        yield address, [p.pid for p in procs[1:]]
    finally:
        # the workers first: a worker whose scheduler is gone keeps trying to reconnect
        for p in (*procs[1:], procs[0]):
            p.terminate()
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def test_sweep_through_a_running_cluster(grid, crane_fmu, serial, dask_cluster, tmp_path):
    address, worker_pids = dask_cluster
    client_dir = tmp_path / "client"
    client_dir.mkdir()
    out = client_dir / "out"
    proc = subprocess.run([sys.executable, "-m", "crane_scenarios", "sweep", str(grid),
                           "--scheduler", address, "--fmu", str(crane_fmu), "--out", str(out),
                           "--series", "-q"], cwd=client_dir, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    table = pd.read_parquet(out / "results.parquet")
    pd.testing.assert_frame_equal(table[KEYS], serial[KEYS], check_exact=True)
    pids = {int(w.rsplit(":", 1)[1]) for w in table["worker"]}
    assert pids <= set(worker_pids)
    series = sorted((out / "series").glob("run-*.parquet"))
    assert len(series) == 6
    first = pd.read_parquet(series[0])
    assert len(first) == 301 and first["time"].iloc[-1] == pytest.approx(3.0)
    assert first["girder.speed"].iloc[-1] == pytest.approx(0.625)   # 0.25 m/s2 for 2.5 s
    assert sorted(p.name for p in (out / "figures").iterdir()) == \
        ["heatmaps.png", "vs_payload.png", "vs_rope_length.png"]
    assert not (client_dir / "dist").exists()


# --------------------------------------------------------------------------- failures, resume

def test_invalid_variant_is_recorded_and_the_others_kept(tmp_path, standalone_fmu, serial):
    # the standalone FMU (the sweeps' default): a failed run of the pythonfmu FMU may crash
    # the process after (pythonfmu 0.7.0's binary, tests/fmu/test_fmu_cosimulation.py)
    path = sweep_file(tmp_path, [1.0e4, -5.0, 3.0e4], [8.0])
    df = sweep(path, workers=0, fmu=standalone_fmu)
    assert list(df["status"]) == ["ok", "failed", "ok"]
    bad = df.iloc[1]
    assert "cargo.m" in bad["error"] and "-5" in bad["error"], bad["error"]
    assert np.isnan(bad[list(METRICS)].astype(float)).all()
    good = df[df["status"] == "ok"].reset_index(drop=True)
    ref = serial[serial["rope_length"] == 8.0].reset_index(drop=True)
    pd.testing.assert_frame_equal(good[list(METRICS)], ref[list(METRICS)], check_exact=True)


def _rows_on_disk(out: Path) -> pd.DataFrame:
    parts = sorted((out / "parts").glob("part-*.parquet"))
    if not parts:
        return pd.DataFrame()
    return pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True)


def test_resume_after_killing_the_client(tmp_path, crane_fmu):
    path = sweep_file(tmp_path, [1.0e4, 2.0e4, 3.0e4], [4.0, 6.0, 8.0, 12.0], duration=4.0)
    out = tmp_path / "out"
    client = subprocess.Popen([sys.executable, "-m", "crane_scenarios", "sweep", str(path),
                               "--workers", "1", "--fmu", str(crane_fmu), "--out", str(out), "-q"],
                              cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while _rows_on_disk(out).empty and client.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        children = psutil.Process(client.pid).children(recursive=True)
        client.send_signal(signal.SIGKILL)   # no clean-up, no flush
        client.wait(timeout=30)
    finally:
        if client.poll() is None:
            client.kill()
    assert client.returncode == -signal.SIGKILL, client.stderr.read().decode()
    # the LocalCluster's worker processes do not outlive their client
    gone, alive = psutil.wait_procs(children, timeout=30)
    assert not alive, alive
    before = _rows_on_disk(out)
    assert 0 < len(before) < 12 and not (out / "results.parquet").exists()

    messages = []
    resumed = sweep(path, out=out, workers=0, fmu=crane_fmu, progress=messages.append,
                    figures=False)
    assert any(f"{len(before)} of 12 runs done, {12 - len(before)} to compute" in m for m in messages)
    # rows computed before the kill are kept as they were (same wall time, same worker)
    kept = resumed.set_index("run").loc[before["run"]]
    assert list(kept["wall_time"]) == list(before["wall_time"])
    assert list(kept["worker"]) == list(before["worker"])
    uninterrupted = sweep(path, workers=0, fmu=crane_fmu)
    pd.testing.assert_frame_equal(resumed[KEYS], uninterrupted[KEYS], check_exact=True)
    on_disk = pd.read_parquet(out / "results.parquet")
    pd.testing.assert_frame_equal(on_disk[KEYS], uninterrupted[KEYS], check_exact=True)
    assert not (out / "parts").exists()
    # a complete sweep re-run computes nothing
    messages.clear()
    sweep(path, out=out, workers=0, fmu=crane_fmu, progress=messages.append, figures=False)
    assert any("12 of 12 runs done, 0 to compute" in m for m in messages)


def test_a_worker_killed_mid_run_is_replaced_and_its_run_rescheduled(tmp_path, crane_fmu):
    """SIGKILL of a LocalCluster worker process while it runs: its nanny starts a new one,
    Dask reschedules the lost run, and the sweep finishes with every run and the metrics of
    an undisturbed sweep."""
    path = sweep_file(tmp_path, [1.0e4, 3.0e4], [4.0, 8.0, 12.0], duration=60.0)
    out = tmp_path / "out"
    client = subprocess.Popen([sys.executable, "-m", "crane_scenarios", "sweep", str(path),
                               "--workers", "2", "--fmu", str(crane_fmu), "--out", str(out),
                               "-q"], cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while _rows_on_disk(out).empty and client.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        first = _rows_on_disk(out)
        assert len(first) == 1, first   # the first row is written at once
        # that worker started its next run right after: killed in the middle of it (0.4 s)
        victim = int(first["worker"].iloc[0].rsplit(":", 1)[1])
        os.kill(victim, signal.SIGKILL)
        _, err = client.communicate(timeout=180)
    finally:
        if client.poll() is None:
            client.kill()
    assert client.returncode == 0, err.decode()
    table = pd.read_parquet(out / "results.parquet")
    assert (table["status"] == "ok").all(), table["error"].tolist()
    # the victim's rows are those it finished before the kill (one, unless the poll above was
    # late by a whole run); the run it was in the middle of was run by another worker
    pids = table["worker"].str.rsplit(":", n=1).str[1].astype(int)
    assert 1 <= (pids == victim).sum() <= 2 and len(set(pids)) >= 2
    undisturbed = sweep(path, workers=0, fmu=crane_fmu)
    pd.testing.assert_frame_equal(table[KEYS], undisturbed[KEYS], check_exact=True)


def test_changed_sweep_or_fmu_refused_unless_restart(tmp_path, crane_fmu):
    out = tmp_path / "out"
    first = sweep_file(tmp_path, [1.0e4], [4.0], duration=0.5, name="first")
    sweep(first, out=out, workers=0, fmu=crane_fmu, figures=False)
    changed = sweep_file(tmp_path, [1.0e4], [5.0], duration=0.5, name="changed")
    with pytest.raises(SweepError, match="sweep definition.*--restart"):
        sweep(changed, out=out, workers=0, fmu=crane_fmu)
    other_fmu = tmp_path / "other.fmu"
    with zipfile.ZipFile(crane_fmu) as src, zipfile.ZipFile(other_fmu, "w") as dst:
        for item in src.infolist():
            dst.writestr(item, src.read(item.filename))
        dst.writestr("documentation/note.txt", "another build")
    with pytest.raises(SweepError, match="the FMU.*--restart"):
        sweep(first, out=out, workers=0, fmu=other_fmu)
    df = sweep(changed, out=out, workers=0, fmu=crane_fmu, restart=True, figures=False)
    assert list(df["rope_length"]) == [5.0] and (df["status"] == "ok").all()


# --------------------------------------------------------------------------- sweep files

def test_shipped_sweep_loads():
    s = load_sweep(ROOT / "sweeps" / "industrial_payload.toml")
    assert len(s.points) == 20 and s.duration == 60.0
    sv = s.start_values(19)
    assert sv["cargo.m"] == 30000.0 and sv["rope1.l"] == sv["rope2.l"] == 16.0
    assert sv["cargo.J"] == pytest.approx(30000.0 * 8.0**2 / 12)


def test_latin_hypercube_samples(tmp_path):
    path = tmp_path / "lhs.toml"
    path.write_text(f"""
[sweep]
scenario = "{INDUSTRIAL.as_posix()}"
design = "samples"
samples = 50
seed = 7
[[quantity]]
parameters = ["cargo.m"]
uniform = [1.0e4, 3.0e4]
[[quantity]]
name = "EA"
parameters = ["rope1.EA", "rope2.EA"]
loguniform = [1.0e7, 1.0e8]
""")
    a, b = load_sweep(path), load_sweep(path)
    assert a.points == b.points and len(a.points) == 50
    m = np.array([p[0] for p in a.points])
    ea = np.array([p[1] for p in a.points])
    # one sample in each of the 50 equal strata of every dimension
    assert sorted(np.floor((m - 1.0e4) / 2.0e4 * 50).astype(int)) == list(range(50))
    assert sorted(np.floor(np.log(ea / 1.0e7) / np.log(10.0) * 50).astype(int)) == list(range(50))
    assert a.start_values(3)["rope2.EA"] == a.points[3][1]


@pytest.mark.parametrize("body, message", [
    ('[[quantity]]\nparameters = ["rope3.l"]\nvalues = [1.0]', 'unknown parameter'),
    ('[[quantity]]\nparameters = ["cargo.m"]\nvalues = []', 'values: must be a non-empty list'),
    ('[[quantity]]\nparameters = ["cargo.m"]\nuniform = [1.0, 2.0]', 'a grid takes'),
    ('[[quantity]]\nparameters = ["girder.modes"]\nvalues = [2.5]', 'integer parameter'),
    ('[[quantity]]\nparameters = ["cargo.m", "cargo.J"]\nvalues = [1.0]', 'needed when the quantity sets several'),
])
def test_bad_sweep_files_name_the_key(tmp_path, body, message):
    path = tmp_path / "bad.toml"
    path.write_text(f'[sweep]\nscenario = "{INDUSTRIAL.as_posix()}"\n{body}\n')
    with pytest.raises(ScenarioError, match=message):
        load_sweep(path)


INLINE_TABLES = """
[{p}scenario]
duration = 2.0
step = 0.01
[{p}parameters]
"girder.modes" = 2
"rope1.l" = 3.0
"rope2.l" = 3.0
[{p}initial]
state = "equilibrium"
thetaX1 = 0.02
[{p}drive.girder]
profile = "trapezoid"
v_max = 0.2
t0 = 0.0
t1 = 0.5
t2 = 1.0
t3 = 1.5
"""
PAYLOAD_QUANTITY = """
[[quantity]]
parameters = ["cargo.m"]
values = [0.8, 1.2]
"""


def test_inline_base_scenario_equals_the_same_scenario_file(tmp_path, crane_fmu):
    """A sweep file's [base] tables are the scenario: the same runs (start values, drive,
    length, fingerprint) and the same metrics as with the same scenario as a file."""
    scenario = tmp_path / "base.toml"
    scenario.write_text(INLINE_TABLES.format(p="") + '[vary]\nname = "payload"\n'
                        'parameters = ["cargo.m"]\nvalues = [1.0]\n')
    by_file = tmp_path / "by_file.toml"
    by_file.write_text(f'[sweep]\nscenario = "base.toml"\n{PAYLOAD_QUANTITY}')
    inline = tmp_path / "inline.toml"
    inline.write_text(f"[sweep]\n{INLINE_TABLES.format(p='base.')}{PAYLOAD_QUANTITY}")
    a, b = load_sweep(by_file), load_sweep(inline)
    assert a.start_values(1) == b.start_values(1)
    assert b.start_values(1)["init.thetaX1"] == 0.02 and b.start_values(1)["cargo.m"] == 1.2
    assert (a.duration, a.step, a.drive) == (b.duration, b.step, b.drive) == (2.0, 0.01, a.drive)
    assert a.digest() == b.digest()
    ra, rb = sweep(a, workers=0, fmu=crane_fmu), sweep(b, workers=0, fmu=crane_fmu)
    assert (rb["status"] == "ok").all(), rb["error"].tolist()
    pd.testing.assert_frame_equal(ra[["run", "cargo.m", *METRICS]], rb[["run", "cargo.m", *METRICS]],
                                  check_exact=True)


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace('"rope1.l"', '"rope3.l"'), r'\[base.parameters\] "rope3.l": unknown parameter'),
    (lambda t: t.replace("state = ", "state = 'hanging' #"), r"\[base.initial\] state: must be one of"),
    (lambda t: t.replace("[base.scenario]\nduration = 2.0\nstep = 0.01", ""), r"\[base\]: missing table \[base.scenario\]"),
    (lambda t: t.replace("v_max = 0.2", "v_max = 0.2\nspeed = 1.0"), r"\[base.drive.girder\]: unknown key 'speed'"),
    (lambda t: t.replace("[sweep]", '[sweep]\nscenario = "x.toml"'), r"\[sweep\] scenario: .*either as a file .* or inline"),
    (lambda t: t.replace("[sweep]", '[sweep]\nvariant = "EA_1"'), r"'EA_1' is not a run of \[base\]; its runs are: base"),
])
def test_inline_base_errors_name_the_base_table(tmp_path, edit, message):
    path = tmp_path / "inline.toml"
    path.write_text(edit(f"[sweep]\n{INLINE_TABLES.format(p='base.')}{PAYLOAD_QUANTITY}"))
    with pytest.raises(ScenarioError, match=message):
        load_sweep(path)


# --------------------------------------------------------------------------- the industrial crane

def test_industrial_crane_starts_at_its_static_sag(crane_fmu):
    s = load(INDUSTRIAL)
    for run in s.variants:
        p = Parameters.from_fmi(run.start_values).validate()
        first = runner.simulate_run(crane_fmu, run.start_values, s.drive, 0.01, 0.01)[0]
        half = p.mp * p.g / 2
        loads = [(p.X1_0, p.m1 * p.g + p.mu_r * p.g * p.l1 + half),
                 (p.X2_0, p.m2 * p.g + p.mu_r * p.g * p.l2 + half)]
        for name, x in (("girder.w1", p.X1_0), ("girder.w2", p.X2_0), ("girder.wMid", p.L / 2)):
            exact = two_load_deflection(x, loads, p.L, p.EI_w)
            assert first[name] == pytest.approx(exact, rel=1e-2), (run.label, name)
        assert abs(first["rope1.thetaX"]) < 1e-12 and abs(first["girder.vMid"]) < 1e-12


def test_industrial_crane_runs_its_drives_through_the_fmu(crane_fmu):
    s = load(INDUSTRIAL)
    run = s.variants[-1]   # 30 t
    r = runner.simulate_run(crane_fmu, run.start_values, s.drive, s.duration, s.step)
    assert len(r) == 6001
    end = r[-1]
    assert end["girder.y"] == pytest.approx(0.625 * 12.5, rel=1e-12)       # trapezoid's area
    assert end["trolley1.x"] == pytest.approx(8.25 + 0.30 * 10.0, rel=1e-12)
    assert end["trolley2.x"] == pytest.approx(14.25 + 0.30 * 10.0, rel=1e-12)
    assert abs(end["girder.speed"]) < 1e-12 and abs(end["trolley1.speed"]) < 1e-12
    # the load swings in both planes, driven by both drives, and keeps swinging after them
    for a in ("rope1.thetaX", "rope1.thetaY"):
        assert 0.005 < np.abs(r[a]).max() < 0.1
    assert np.abs(r["rope1.thetaX"][r["time"] > 32]).max() > 0.005
    assert np.abs(r["constraintResidual"]).max() < 1e-9
    assert r["rope1.tension"].max() > 0.5 * 30000 * 9.81


def _mode_periods(p):
    """Periods (s) of the linear swing mode along y and of the lowest bounce mode (the first
    with rope stretch in its shape), about the equilibrium."""
    from crane import modes

    w, shapes = modes.natural_frequencies(p)
    rel = np.abs(shapes) / np.abs(shapes).max(axis=0)
    n, m = p.n_girder, p.n_rope
    stretch = slice(2 * n, 2 * n + 2 * m)
    theta_y = [2 * n + 2 * m + 1, 2 * n + 2 * m + 3]
    swing = next(k for k in range(len(w)) if rel[theta_y, k].max() > 0.5)
    bounce = next(k for k in range(len(w)) if rel[stretch, k].max() > 0.1)
    return 2 * np.pi / w[swing], 2 * np.pi / w[bounce]


def test_metric_periods_are_the_linear_modes_of_the_industrial_crane():
    from crane import simulate
    from crane_scenarios.sweeps import metrics as sweep_metrics

    s = load(INDUSTRIAL)
    p = Parameters.from_fmi(s.variants[1].start_values)   # 20 t
    swing, bounce = _mode_periods(p)
    # a free swing along y from the equilibrium, and the bounce from the undeformed state
    free = simulate(p.replace(theta_y1=0.02, theta_y2=0.02), 60.0, 0.01)
    m = sweep_metrics.measure(free, 0.0, True)
    assert m["swing_period"] == pytest.approx(swing, rel=1e-3)   # measured 4e-5
    dropped = simulate(p.replace(equilibrium=False), 20.0, 0.01)
    m = sweep_metrics.measure(dropped, 0.0, True)
    assert m["bounce_period"] == pytest.approx(bounce, rel=1e-3)  # measured 1e-7
    assert np.isnan(m["swing_period"])   # the ropes hang straight: no swing to measure
    assert m["swing1_residual"] == m["swing1_max"]   # no drive: at rest from t = 0


@pytest.mark.slow
@pytest.mark.parametrize("length", [8.0, 12.0])
def test_swing_period_of_a_driven_run_is_the_linearizations(length):
    """A sweep run that drives the girder (a trapezoid move of 15 s, then free): the swing
    period, measured after the drives stop, is crane.linearize's swing mode along y to 1e-3
    (the whole run's spectral peak, driven phase included, was 0.4-1.1 % off)."""
    from crane import linearize, simulate
    from crane.profiles import Trapezoid, step_accelerations
    from crane_scenarios.sweeps import metrics as sweep_metrics

    s = load(INDUSTRIAL)
    p = Parameters.from_fmi(s.variants[1].start_values).replace(l1=length, l2=length)
    swing, _ = _mode_periods(p)             # which mode is the swing along y
    omega = linearize(p).omega
    swing = 2 * np.pi / omega[np.argmin(np.abs(omega - 2 * np.pi / swing))]   # crane.linearize's
    drive = step_accelerations(0.01, girder=Trapezoid(0.5, 0.0, 5.0, 10.0, 15.0))
    r = simulate(p, 15.0 + 6 * swing, 0.01, drive)
    m = sweep_metrics.measure(r, 15.0, True)
    assert m["swing_period"] == pytest.approx(swing, rel=1e-3)
