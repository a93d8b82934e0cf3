"""The crane in motion: a scenario run's CSV rendered as an animation (GIF, or MP4 with ffmpeg).

Each run is a column of three panels: the front view (x-z: girder, both trolleys, the ropes,
the cargo), the side view (y-z) and the swing-angle trace up to the frame's time. The girder's
deflections are drawn scaled up (the label says by how much): at the crane's scale they are
millimetres. The girder's line between the three outputs that sample it (under each trolley,
at mid-span) and its simple supports is a cubic spline, a picture, not the modal solution.

Everything drawn comes from the CSV's outputs except two lengths that are parameters, the span
``girder.L`` and the lug distance ``cargo.d`` (:class:`Geometry`): the caller passes them
(the command reads them from the run's scenario file), else they are the baseline's.
"""
from __future__ import annotations

import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FPS = 5                 # frames per second of the animation
DPI = 80
COLUMN_SIZE = (5.2, 3.6)  # inches per run: small frames keep a GIF cheap to render and load


class AnimationError(ValueError):
    """A run that cannot be animated; the message names the file and what is missing."""


@dataclass(frozen=True)
class Geometry:
    L: float    # m, girder span
    d: float    # m, distance between the cargo's lugs

    @classmethod
    def of(cls, fmi_values: dict) -> "Geometry":
        """From FMU parameter values (name -> value); the baseline's where one is missing."""
        from crane.parameters import Parameters

        p = Parameters.from_fmi({k: v for k, v in fmi_values.items() if k in ("girder.L", "cargo.d")})
        return cls(p.L, p.d)


def resolve(run: str, results: Path = Path("results")) -> Path:
    """A CSV path, or a run name ``scenario/run`` (e.g. ``case1/EA_2.8e4``) in ``results``."""
    p = Path(run)
    if p.suffix == ".csv":
        if not p.is_file():
            raise AnimationError(f"{p}: no such file")
        return p
    candidate = Path(results) / (run + ".csv")
    if candidate.is_file():
        return candidate
    names = sorted(str(c.relative_to(results).with_suffix(""))
                   for c in Path(results).glob("*/*.csv")) if Path(results).is_dir() else []
    hint = f"; runs there: {', '.join(names[:8])}{' ...' if len(names) > 8 else ''}" if names \
        else f"; run `crane-scenarios run --all --out {results}` first"
    raise AnimationError(f"no run {run!r} in {results}{hint}")


NEEDED = ("time", "girder.y", "trolley1.x", "trolley2.x", "girder.w1", "girder.w2",
          "girder.wMid", "girder.v1", "girder.v2", "girder.vMid", "cargo.x", "cargo.y",
          "cargo.z", "cargo.pitch", "cargo.yaw", "rope1.thetaX", "rope1.thetaY")


def read_run(csv: Path) -> dict:
    """The columns the animation draws, as arrays (SI units)."""
    from fmpy.util import read_csv

    data = read_csv(str(csv))
    missing = [n for n in NEEDED if n not in data.dtype.names]
    if missing:
        raise AnimationError(f"{csv}: not a crane run, it lacks the column(s) {', '.join(missing)}")
    return {n: np.asarray(data[n], dtype=float) for n in NEEDED}


def frame_times(t: np.ndarray, fps: float, duration: float | None, start: float,
                end: float | None) -> np.ndarray:
    """The simulation times (s) of the frames: ``fps * duration`` frames spread evenly over
    [start, end]. duration None: the window's own length (real time)."""
    end = t[-1] if end is None else min(end, t[-1])
    start = max(start, t[0])
    if end <= start:
        raise AnimationError(f"empty time window [{start}, {end}] s (the run spans "
                             f"{t[0]}..{t[-1]} s)")
    if fps <= 0:
        raise AnimationError(f"fps = {fps}: must be positive")
    duration = end - start if duration is None else duration
    n = int(round(fps * duration))
    if n < 1:
        raise AnimationError(f"fps * duration = {fps * duration}: must give at least one frame")
    return np.linspace(start, end, n)


def deflection_scale(runs: list[dict], geometry: list[Geometry]) -> float:
    """A round factor (1, 2 or 5 times a power of ten) that draws the largest deflection of
    the girder at about 5 % of its span; 1 for a rigid girder."""
    biggest = max(max(np.max(np.abs(r[k])) for k in ("girder.w1", "girder.w2", "girder.wMid",
                                                     "girder.v1", "girder.v2", "girder.vMid"))
                  / g.L for r, g in zip(runs, geometry))
    if biggest <= 0:
        return 1.0
    raw = 0.05 / biggest
    power = 10 ** np.floor(np.log10(raw))
    return float(max(1.0, max(m * power for m in (1, 2, 5) if m * power <= raw)))


class _Bar:
    """A text progress bar on stderr, fed by matplotlib's ``progress_callback``."""

    WIDTH = 30

    def __init__(self, out: Path):
        self.out, self.t0 = out, time.monotonic()
        self.tty = sys.stderr.isatty()

    def __call__(self, i: int, n: int) -> None:
        done = i + 1
        if self.tty or done == n or (10 * done) // n > (10 * i) // n:
            filled = self.WIDTH * done // n
            print(f"{chr(13) if self.tty else ''}{self.out.name}: [{'#' * filled}"
                  f"{' ' * (self.WIDTH - filled)}] {done}/{n} frames, "
                  f"{time.monotonic() - self.t0:.1f} s", end="" if self.tty and done < n else "\n",
                  file=sys.stderr, flush=True)


def _lugs(r: dict, t: float, d: float):
    """Both lug positions (x, y, z) at time t, from the cargo's centre, pitch and yaw."""
    c = np.array([np.interp(t, r["time"], r[k]) for k in ("cargo.x", "cargo.y", "cargo.z")])
    pitch, yaw = (np.interp(t, r["time"], r[k]) for k in ("cargo.pitch", "cargo.yaw"))
    n = np.array([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), -np.sin(pitch)])
    return c - 0.5 * d * n, c + 0.5 * d * n, pitch, yaw


def _swing_span(r: dict, times) -> float:
    """The largest |angle| of rope 1 in the time window (deg)."""
    win = (r["time"] >= times[0]) & (r["time"] <= times[-1])
    return max(np.max(np.abs(r["rope1.thetaX"][win])), np.max(np.abs(r["rope1.thetaY"][win])),
               1e-5) * 180 / np.pi


class _Column:
    """The three panels of one run and the artists a frame moves."""

    def __init__(self, fig, grid, col, r, g, scale, title, times, span):
        self.r, self.g, self.scale = r, g, scale
        front = fig.add_subplot(grid[0, 2 * col])
        side = fig.add_subplot(grid[0, 2 * col + 1], sharey=front)
        self._views(front, side, title, (r["time"] >= times[0]) & (r["time"] <= times[-1]))
        self._trace(fig.add_subplot(grid[1, 2 * col:2 * col + 2]), times, span)

    def _views(self, front, side, title, win) -> None:
        """Front (x-z) and side (y-z) axes, sized to what the run reaches in the window."""
        r, g = self.r, self.g
        depth = np.max(r["cargo.z"][win]) + 0.6 * g.d
        y_lo, y_hi = np.min(r["cargo.y"][win]), np.max(r["cargo.y"][win])
        y_half = 0.75 * max(0.5 * (y_hi - y_lo), depth)   # never narrower than the ropes hang
        for ax in (front, side):
            ax.set_ylim(depth, -0.15 * depth)  # z points down
            ax.tick_params(labelsize=6)
        front.set_xlim(-0.05 * g.L, 1.05 * g.L)
        side.set_xlim(0.5 * (y_lo + y_hi) - y_half, 0.5 * (y_lo + y_hi) + y_half)
        front.set_title(f"{title}: front (x-z), girder deflection x{self.scale:g}", fontsize=7)
        side.set_title("side (y-z)", fontsize=7)
        front.set_xlabel("x [m]", fontsize=6, labelpad=1)
        side.set_xlabel("y [m]", fontsize=6, labelpad=1)
        front.set_ylabel("z [m], down", fontsize=6, labelpad=1)
        side.tick_params(labelleft=False)
        front.plot([0, g.L], [0, 0], "^", color="0.3", ms=6, clip_on=False)  # the supports
        self.girder, = front.plot([], [], "-", color="tab:blue", lw=2)
        self.trolleys, = front.plot([], [], "s", color="tab:orange", ms=5)
        self.ropes_f, = front.plot([], [], "-", color="0.2", lw=0.8)
        self.cargo_f, = front.plot([], [], "-", color="tab:red", lw=4, solid_capstyle="butt")
        self.girder_s, = side.plot([], [], "o", color="tab:blue", ms=4)
        self.trolleys_s, = side.plot([], [], "s", color="tab:orange", ms=5)
        self.ropes_s, = side.plot([], [], "-", color="0.2", lw=0.8)
        self.cargo_s, = side.plot([], [], "-", color="tab:red", lw=4, solid_capstyle="butt")
        self.stamp = front.text(0.5, 0.04, "", transform=front.transAxes, fontsize=6,
                                ha="center", family="monospace")

    def _trace(self, trace, times, span: float) -> None:
        """The swing angles of rope 1 against time, +-span deg."""
        trace.set_xlim(times[0], times[-1])
        trace.set_ylim(-1.1 * span, 1.1 * span)
        trace.tick_params(labelsize=6)
        trace.set_xlabel("t [s]", fontsize=6, labelpad=1)
        trace.set_ylabel("rope 1 [deg]", fontsize=6, labelpad=1)
        self.tx, = trace.plot([], [], color="tab:green", lw=0.9, label="theta_x (in-plane)")
        self.ty, = trace.plot([], [], color="tab:purple", lw=0.9, label="theta_y (out-of-plane)")
        trace.legend(fontsize=5, loc="upper right", frameon=False)

    def draw(self, t: float) -> list:
        from scipy.interpolate import CubicSpline

        r, g, s = self.r, self.g, self.scale
        at = {k: np.interp(t, r["time"], r[k]) for k in NEEDED[1:10]}
        x1, x2 = at["trolley1.x"], at["trolley2.x"]
        knots = sorted({0.0: 0.0, g.L: 0.0, 0.5 * g.L: at["girder.wMid"],
                        x1: at["girder.w1"], x2: at["girder.w2"]}.items())
        xs = np.array([k for k, _ in knots])
        keep = np.concatenate(([True], np.diff(xs) > 1e-6 * g.L))
        xs, ws = xs[keep], np.array([w for _, w in knots])[keep]
        grid = np.linspace(0, g.L, 60)
        w = CubicSpline(xs, ws, bc_type="natural")(grid) if len(xs) > 2 else 0 * grid
        self.girder.set_data(grid, s * w)
        top = [(x1, at["girder.y"] + s * at["girder.v1"], s * at["girder.w1"]),
               (x2, at["girder.y"] + s * at["girder.v2"], s * at["girder.w2"])]
        p1, p2, pitch, yaw = _lugs(r, t, g.d)
        self.trolleys.set_data([top[0][0], top[1][0]], [top[0][2], top[1][2]])
        self.ropes_f.set_data([top[0][0], p1[0], np.nan, top[1][0], p2[0]],
                              [top[0][2], p1[2], np.nan, top[1][2], p2[2]])
        self.cargo_f.set_data([p1[0], p2[0]], [p1[2], p2[2]])
        self.girder_s.set_data([at["girder.y"] + s * at["girder.vMid"]], [s * at["girder.wMid"]])
        self.trolleys_s.set_data([top[0][1], top[1][1]], [top[0][2], top[1][2]])
        self.ropes_s.set_data([top[0][1], p1[1], np.nan, top[1][1], p2[1]],
                              [top[0][2], p1[2], np.nan, top[1][2], p2[2]])
        self.cargo_s.set_data([p1[1], p2[1]], [p1[2], p2[2]])
        deg = 180 / np.pi
        self.stamp.set_text(f"t = {t:5.1f} s  pitch {pitch * deg:+5.2f} deg  "
                            f"yaw {yaw * deg:+5.2f} deg")
        upto = r["time"] <= t
        self.tx.set_data(r["time"][upto], r["rope1.thetaX"][upto] * deg)
        self.ty.set_data(r["time"][upto], r["rope1.thetaY"][upto] * deg)
        return [self.girder, self.trolleys, self.ropes_f, self.cargo_f, self.girder_s,
                self.trolleys_s, self.ropes_s, self.cargo_s, self.stamp, self.tx, self.ty]


def animate(csvs, out, fps: float = FPS, duration: float | None = None, start: float = 0.0,
            end: float | None = None, scale: float | None = None, titles=None,
            geometry=None, progress: bool = True) -> Path:
    """Render one run, or several side by side, as an animation; returns the file written.

    csvs: CSV file(s) written by ``crane-scenarios run`` or ``closed-loop``; out: ``.gif``
    or ``.mp4`` (needs ffmpeg); fps: frames per second; duration: the animation's length in
    s (default: the time window's, i.e. real time); start, end: the simulated time window in
    s (default: the whole run); scale: the factor the girder's deflection is drawn with
    (default: a round one that makes it visible); titles: one label per run (default: the
    file names); geometry: one :class:`Geometry` per run (default: the baseline crane's);
    progress: a progress bar on stderr.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    csvs = [Path(c) for c in ([csvs] if isinstance(csvs, (str, Path)) else csvs)]
    out = Path(out)
    if out.suffix not in (".gif", ".mp4"):
        raise AnimationError(f"{out}: the animation is written as .gif or .mp4")
    if out.suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise AnimationError(f"{out}: MP4 needs ffmpeg on the PATH; write a .gif instead")
    runs = [read_run(c) for c in csvs]
    geometry = list(geometry) if geometry else [Geometry.of({}) for _ in csvs]
    times = frame_times(runs[0]["time"], fps, duration, start, end)
    scale = deflection_scale(runs, geometry) if scale is None else float(scale)
    if not scale > 0:
        raise AnimationError(f"scale = {scale}: must be positive")
    titles = titles or [f"{c.parent.name}/{c.stem}" for c in csvs]
    n = len(runs)
    fig = plt.figure(figsize=(COLUMN_SIZE[0] * n, COLUMN_SIZE[1]), dpi=DPI)
    grid = fig.add_gridspec(2, 2 * n, width_ratios=[3, 1] * n, height_ratios=[2.2, 1],
                            left=0.08 / n, right=1 - 0.02 / n, top=0.92, bottom=0.1,
                            wspace=0.12, hspace=0.45)
    span = max(_swing_span(r, times) for r in runs)   # one angle scale: runs compare
    columns = [_Column(fig, grid, i, r, g, scale, title, times, span)
               for i, (r, g, title) in enumerate(zip(runs, geometry, titles))]
    out.parent.mkdir(parents=True, exist_ok=True)
    bar = _Bar(out) if progress else (lambda i, n: None)
    try:
        frames = _frames(fig, columns, times, bar)
        if out.suffix == ".gif":
            _write_gif(out, frames, fps)
        else:
            _write_mp4(out, frames, fps)
    finally:
        plt.close(fig)
    return out


def _frames(fig, columns, times, bar):
    """Every frame as an RGB array. The axes, ticks and labels are drawn once; a frame
    redraws only what moves on that background (matplotlib's blitting), which makes a frame
    several times cheaper than redrawing the figure."""
    moving = [a for c in columns for a in c.draw(times[0])]
    for a in moving:
        a.set_animated(True)
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    frames = []
    for k, t in enumerate(times):
        canvas.restore_region(background)
        for c in columns:
            for a in c.draw(t):
                fig.draw_artist(a)
        frames.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
        bar(k, len(times))
    return frames


def _write_gif(out: Path, frames, fps: float) -> None:
    """A looping GIF with Pillow (matplotlib's own dependency; as its PillowWriter writes)."""
    from PIL import Image

    # one palette for all frames, no dithering: a third smaller than a palette per frame
    # and free of flicker; the last frame holds every colour (the traces drawn in full)
    palette = Image.fromarray(frames[-1]).quantize(colors=64, method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE)
              for f in frames]
    images[0].save(out, save_all=True, append_images=images[1:], loop=0,
                   duration=1000.0 / fps, optimize=False)


def _write_mp4(out: Path, frames, fps: float) -> None:
    """An H.264 MP4 through ffmpeg (matplotlib's FFMpegWriter pipes raw frames to it)."""
    import subprocess

    h, w = frames[0].shape[:2]
    cmd = ["ffmpeg", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
           "-s", f"{w}x{h}", "-r", str(fps), "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2",
           "-pix_fmt", "yuv420p", "-vcodec", "libx264", str(out)]
    subprocess.run(cmd, input=b"".join(f.tobytes() for f in frames), check=True)
