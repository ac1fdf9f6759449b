"""The evaluation horizon: the one time at which every claim is read, and the peak stress
that fixes it.

The paper reports its state "at 3 x 10^6 steps", but it states no timestep, so that
horizon is known in seconds only to a range (SPEC, Sec. 1). A horizon fixed by a
published *state* instead makes the comparison one of like with like:

* **calibrated** (the default): the first time after its surge at which the baseline
  case's peak vertical stress, smoothed, has fallen by the paper's 76 -> 66 kPa (13.2 %)
  at GWL 4 m (Sec. 3.3.2, Figure 17). One published number of the baseline alone fixes
  it; it is an *anchor* of the claims table, stated and never counted, and every claim
  read there is a prediction.
* **paper_steps**: the time of the paper's 3 x 10^6 steps under this profile's
  step-to-seconds mapping (the ``paper_step`` series), kept for comparison.

Which peak (``PEAK_RULES``)
---------------------------
* ``above_pipe`` (the default): the peak the paper's Figures 9, 14 and 17 show. Its
  domain peak lies at the shoulders above the pipe (77 kPa shoulder surge in Sec. 3.2.1,
  76 kPa domain peak in Sec. 3.3.2), so it is read there: the largest measurement circle
  (radius ``CIRCLE_RADIUS_D`` pipe diameters, read from the fine stress map:
  :mod:`leakdem.measure.circles`) whose centre lies from the crown (the opening's mouth)
  up to one radius below the initial surface, within ``WINDOW_HALF_WIDTH_D`` pipe
  diameters of the defect's vertical (the window of Figure 11: x 1.5-6.5 m about the
  pipe at x = 4 m), and which touches no wall and not the pipe.
* ``domain``: the recorded ``peak_szz`` series, the largest stress cell of the whole box
  (walls and pipe excluded) on leakage.stress_cell cells. In our runs it lies beside the
  pipe's lower half, not at the shoulders (``peak_location.md``): it is kept selectable
  and its horizon is reported beside the default's.

With replicates of the baseline (independent bed seeds) the calibrated horizon is the
median of theirs, and their range is reported as its uncertainty.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..measure.circles import circle_average, circle_valid, window_peaks
from ..measure.stress import Grid, wall_cell_mask
from .study import Missing, Run

__all__ = ["Horizon", "PAPER_SURGE_PA", "PAPER_AFTER_PA", "PAPER_FALL", "SMOOTH_S", "smooth", "smoothing_window",
           "calibrated_time", "calibrated_horizon", "paper_steps_horizon", "horizons", "horizons_by_rule",
           "PEAK_RULES", "DEFAULT_PEAK_RULE", "CIRCLE_RADIUS_D", "WINDOW_HALF_WIDTH_D", "PeakWindow",
           "peak_window", "circle_maps", "window_mask", "above_pipe_peak", "peak_series", "smoothed_peak"]

PAPER_SURGE_PA, PAPER_AFTER_PA = 76e3, 66e3         # GWL 4 m, paper Sec. 3.3.2 / Figure 17
PAPER_FALL = 1.0 - PAPER_AFTER_PA / PAPER_SURGE_PA   # 0.1316
# Moving-average window of the domain peak before its fall is read: the paper's curve
# "declines with fluctuations"; a 1 s window (10 samples at the default 0.1 s output) keeps
# the fall from being decided by one cell's force-chain flicker. Runs shorter than three
# windows (the smoke profile's 1.5 s) use a tenth of their length, so the window cannot
# flatten the surge; a run of 3 s or more keeps the full window, so a run cut short (the
# convergence study's half-length runs, the studies' runs to 1.25 x the default's horizon of
# about 2 s) finds the same horizon as the whole run on the same packing.
SMOOTH_S = 1.0
FULL_WINDOW_RUN_S = 3.0 * SMOOTH_S


def smoothing_window(t) -> float:
    """The moving-average window (s) for a series sampled at ``t``."""
    t = np.asarray(t, float)
    span = float(t[-1] - t[0]) if t.size > 1 else 0.0
    if span <= 0 or span >= FULL_WINDOW_RUN_S:
        return SMOOTH_S
    return 0.1 * span


# ---- the peak the paper shows ---------------------------------------------------------
PEAK_RULES = {
    "above_pipe": "peak over measurement circles above the pipe (the paper's Figures 9, 14, 17)",
    "domain": "recorded domain peak (largest stress cell of the box, series peak_szz)",
}
DEFAULT_PEAK_RULE = "above_pipe"
# Circle radius in pipe diameters: 0.2 m for the paper's 1 m pipe. Its 0.4 m diameter is
# smaller than the 0.5 m the paper's shoulder peak moves down (Sec. 3.2.1: z 2.5 -> 2.0 m),
# so that move can be resolved; at the default particle_scale 3 (mean diameter 45 mm) it
# is 4.4 mean diameters, about 60 grains, enough for a contact average whose sample-to-
# sample noise the baseline's replicates measure (claims.md, C5).
CIRCLE_RADIUS_D = 0.2
# Lateral half-width of the window in pipe diameters: the paper's Figure 11 window
# (x 1.5-6.5 m about the 1 m pipe at x = 4 m: 2.5 D either side), the zone whose force
# chains it discusses (Sec. 3.2.2).
WINDOW_HALF_WIDTH_D = 2.5


@dataclass(frozen=True)
class PeakWindow:
    """Where the paper's peak is read (m): circles of ``radius`` centred within
    ``half_width`` of ``x_axis`` at heights ``z_min`` to ``z_max``."""

    radius: float
    x_axis: float
    half_width: float
    z_min: float
    z_max: float

    def describe(self) -> str:
        return (f"circles of radius {self.radius:.2g} m centred from z = {self.z_min:.3g} m (the crown) to "
                f"{self.z_max:.3g} m (one radius below the surface), within {self.half_width:.3g} m of the "
                f"defect's vertical x = {self.x_axis:.3g} m, touching no wall and not the pipe")


def peak_window(run: Run, g: dict | None = None) -> PeakWindow:
    """The default window of a run (its defect's vertical; the crown's for the paper)."""
    g = g or run.geometry()
    D = float(g["pipe_diameter"])
    xa, za = run.axis(g)
    R = CIRCLE_RADIUS_D * D
    return PeakWindow(R, float(xa), WINDOW_HALF_WIDTH_D * D, float(za), run.surface0() - R)


def _grid(x, z) -> Grid:
    dx = float(np.median(np.diff(x))) if x.size > 1 else 1.0
    dz = float(np.median(np.diff(z))) if z.size > 1 else 1.0
    return Grid(np.concatenate([x - 0.5 * dx, [x[-1] + 0.5 * dx]]),
                np.concatenate([z - 0.5 * dz, [z[-1] + 0.5 * dz]]), x, z, dx, dz)


def circle_maps(run: Run, radius: float, g: dict | None = None):
    """``(x, z, maps, valid, note)``: circles of ``radius`` (m) at every cell centre of the
    fine stress map of every sample (Pa, [sample, z, x]), where they are valid (whole, on no
    wall or pipe cell), and the fallback note of :meth:`Run.fine_stress` ("" for the fine
    map). Computed once per run and radius."""
    key = ("circle_maps", round(float(radius), 12))
    if key not in run._cache:
        g = g or run.geometry()
        x, z, szz, note = run.fine_stress()
        excl = wall_cell_mask(_grid(x, z), box=(0.0, g["width"], 0.0),
                              circles=[(g["pipe_x"], g["pipe_z"], 0.5 * g["pipe_diameter"])])
        run._cache[key] = (x, z, circle_average(x, z, szz, radius), circle_valid(x, z, radius, excl), note)
    return run._cache[key]


def window_mask(x, z, valid, w: PeakWindow, min_offset: float = 0.0) -> np.ndarray:
    """Valid circle centres inside the window, at least ``min_offset`` (m) from its axis."""
    X, Z = np.meshgrid(x, z)
    d = np.abs(X - w.x_axis)
    return valid & (d <= w.half_width + 1e-9) & (d >= min_offset - 1e-9) & (Z >= w.z_min - 1e-9) & (Z <= w.z_max + 1e-9)


def above_pipe_peak(run: Run, g: dict | None = None):
    """``(peak, window, note)``: the ``above_pipe`` peak of every sample (a
    :class:`leakdem.measure.circles.WindowPeak`: Pa and m), its window and the fallback note."""
    key = ("above_pipe_peak",)
    if key not in run._cache:
        w = peak_window(run, g)
        x, z, maps, valid, note = circle_maps(run, w.radius, g)
        mask = window_mask(x, z, valid, w)
        if not mask.any():
            raise Missing(f"{run.path.name}: no valid measurement circle in the window ({w.describe()})")
        run._cache[key] = (window_peaks(x, z, maps, mask), w, note)
    return run._cache[key]


def peak_series(run: Run, rule: str = DEFAULT_PEAK_RULE) -> np.ndarray:
    """The peak vertical stress of every sample (Pa) under ``rule`` (PEAK_RULES)."""
    if rule == "domain":
        return run.series("peak_szz")
    if rule == "above_pipe":
        return above_pipe_peak(run)[0].value
    raise ValueError(f"peak rule must be one of {', '.join(PEAK_RULES)}; got {rule!r}")


def smoothed_peak(run: Run, rule: str = DEFAULT_PEAK_RULE):
    """``(t, y)``: the peak under ``rule`` on the moving average the horizon uses (window
    from the whole run); computed once per run and rule."""
    key = ("smoothed_peak", rule)
    if key not in run._cache:
        ts = run.series("t")
        run._cache[key] = (ts, smooth(ts, peak_series(run, rule), run.smoothing_window()))
    return run._cache[key]



@dataclass
class Horizon:
    """One evaluation time (s) and how it was fixed."""

    name: str
    t: float
    rule: str
    replicate_times: list = field(default_factory=list)
    peak_rule: str = DEFAULT_PEAK_RULE

    @property
    def label(self) -> str:
        return f"{self.name} horizon, t = {self.t:.3g} s"


def smooth(t, y, window_s: float | None = None) -> np.ndarray:
    """Centred moving average over ``window_s`` (default :func:`smoothing_window`; an odd
    number of samples, shrinking at the ends); NaN samples are ignored."""
    t = np.asarray(t, float)
    if window_s is None:
        window_s = smoothing_window(t)
    y = np.asarray(y, float)
    if y.size < 2:
        return y.copy()
    dt = float(np.median(np.diff(t)))
    half = max(0, int(round(0.5 * window_s / dt))) if dt > 0 else 0
    out = np.empty_like(y)
    for k in range(y.size):
        seg = y[max(0, k - half):k + half + 1]
        seg = seg[np.isfinite(seg)]
        out[k] = float(seg.mean()) if seg.size else math.nan
    return out


def calibrated_time(t, peak, fall: float = PAPER_FALL, window_s: float | None = None) -> float:
    """First time after the smoothed series' maximum at which it is ``fall`` below it
    (linear between samples); NaN when it never falls that far."""
    t = np.asarray(t, float)
    ys = smooth(t, peak, window_s)
    if not np.isfinite(ys).any():
        return math.nan
    k0 = int(np.nanargmax(ys))
    level = (1.0 - fall) * ys[k0]
    after = np.nonzero(ys[k0:] <= level)[0]
    if after.size == 0:
        return math.nan
    k = k0 + int(after[0])
    if k == k0:
        return float(t[k])
    y0, y1 = ys[k - 1], ys[k]
    return float(t[k - 1] + (level - y0) * (t[k] - t[k - 1]) / (y1 - y0)) if y1 != y0 else float(t[k])


def rule_text(run: Run, rule: str, window_s: float, fall: float = PAPER_FALL) -> str:
    """How a calibrated horizon under ``rule`` is fixed, in words."""
    if rule == "above_pipe":
        try:
            pk, w, note = above_pipe_peak(run)
            what = f"baseline peak sigma_zz above the pipe ({w.describe()}"
            what += f"; {note})" if note else "; fine stress map)"
        except Missing as exc:
            what = f"baseline peak sigma_zz above the pipe ({exc})"
    else:
        what = "baseline recorded domain peak sigma_zz (largest stress cell of the box, series peak_szz)"
    return (f"{what}, {window_s:g} s moving average, first {100 * fall:.1f} % below its surge (paper Sec. 3.3.2, "
            f"Figure 17, GWL 4 m: {PAPER_SURGE_PA / 1e3:.0f} -> {PAPER_AFTER_PA / 1e3:.0f} kPa)")


def calibrated_horizon(replicates: list[Run], fall: float = PAPER_FALL, window_s: float | None = None,
                       rule: str = DEFAULT_PEAK_RULE) -> Horizon:
    """The calibrated horizon from the baseline's replicates (median of their times), on
    the peak of ``rule`` (PEAK_RULES)."""
    if rule not in PEAK_RULES:
        raise ValueError(f"peak rule must be one of {', '.join(PEAK_RULES)}; got {rule!r}")
    if window_s is None:
        window_s = replicates[0].smoothing_window()
    times = [calibrated_time(r.series("t"), peak_series(r, rule), fall, window_s) for r in replicates]
    ok = [x for x in times if math.isfinite(x)]
    text = rule_text(replicates[0], rule, window_s, fall)
    if not ok:
        raise Missing(f"the baseline's peak stress ({rule}) never falls {100 * fall:.1f} % below its surge "
                      f"within the run ({replicates[0].path.name} ends at {replicates[0].series('t')[-1]:.3g} s): "
                      "run longer (leakage.duration)")
    if len(ok) > 1:
        text += f"; median of {len(ok)} replicates"
    return Horizon("calibrated", float(np.median(ok)), text, times, rule)


def paper_steps_horizon(run: Run, paper_steps: float | None = None) -> Horizon:
    """The time of the paper's step count under the run's step-to-seconds mapping."""
    steps = paper_steps if paper_steps is not None else float(run.config().get("leakage", {}).get("paper_steps", 3e6))
    ps, t = run.series("paper_step"), run.series("t")
    if ps.size == 0 or ps[-1] < steps * (1 - 1e-9):
        raise Missing(f"the run ends at {ps[-1] if ps.size else 0:.4g} paper steps, before the paper's {steps:.3g}")
    th = float(np.interp(steps, ps, t))
    return Horizon("paper_steps", th, f"{steps:.3g} PFC steps of the paper at {run.paper_dt:.4g} s per step "
                                      f"(the run's step-to-seconds mapping)")


def horizons(study, rule: str = DEFAULT_PEAK_RULE) -> list[Horizon]:
    """The calibrated (on the peak of ``rule``) and the paper-steps horizon, each where it
    can be fixed."""
    b = study.baseline()
    out = []
    for make in (lambda: calibrated_horizon(study.replicates(b), rule=rule), lambda: paper_steps_horizon(b)):
        try:
            out.append(make())
        except Missing:
            continue
    return out


def horizons_by_rule(study) -> dict:
    """``{rule: Horizon or the reason (str) it could not be fixed}``: the calibrated horizon
    under every peak rule, so both can be stated."""
    out = {}
    for rule in PEAK_RULES:
        try:
            out[rule] = calibrated_horizon(study.replicates(study.baseline()), rule=rule)
        except Missing as exc:
            out[rule] = str(exc)
    return out
