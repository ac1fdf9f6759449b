"""The time law fitted by collapsing whole curves: which exponent alpha in
paper time = scaled time x s^alpha makes the ladder's rungs tell one story.

The ladder's level-crossing fit (:func:`leakdem.studies.ladder.fit_time_exponent`) reads
when each run first reaches a few levels of eroded mass or settlement; that weighs the
onset of erosion, where rungs differ most in how they start, as much as the main phase.
Here every flowing run's curve is mapped to paper time with a trial alpha, the rungs'
mean curves are compared on a common paper-time window, and alpha minimises their
spread: the mean over the window of the variance between rung means, over the squared
mean of the curve (a number without units, so quantities can be pooled). The window is
fixed for all trial exponents, [0, T] with T the shortest paper time any run covers at
any trial alpha, so each alpha is judged on the same stretch of the process.

The uncertainty is a bootstrap over packings: each rung's flowing runs are resampled
with replacement and alpha refitted; the standard deviation of those fits is the
standard error (so a rung of one run adds no resampling noise of its own, which is why
such rungs are left out where others have several).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["CollapseFit", "fit_by_collapse", "collapse_spread", "ALPHA_GRID"]

ALPHA_GRID = np.round(np.arange(1.0, 2.0001, 0.01), 4)
N_WINDOW = 200
N_BOOT = 300


class CollapseFit(dict):
    """``{"alpha", "se", "window_s", "spread" (array over ALPHA_GRID), "spread_at"
    (alpha -> spread), "rungs", "boot"}``; a dict so it writes straight to JSON."""


def _flowing(runs):
    return [r for r in runs if not r["jammed"] and len(r["curves"]["t"]) > 1]


def _window(runs, alphas) -> float:
    """The longest paper time every run covers at every trial exponent."""
    return float(min(r["t_end"] * r["scale"] ** a for r in runs for a in (min(alphas), max(alphas))))


def collapse_spread(runs, quantities, alphas, window, groups=None) -> np.ndarray:
    """Spread between rung means at each trial alpha (summed over ``quantities``).

    ``groups``: ``{scale: [run, ...]}`` (default: the runs by scale)."""
    if groups is None:
        groups = {}
        for r in runs:
            groups.setdefault(r["scale"], []).append(r)
    tau = np.linspace(window / N_WINDOW, window, N_WINDOW)
    out = np.zeros(len(alphas))
    for q in quantities:
        for k, a in enumerate(alphas):
            means = np.array([np.mean([np.interp(tau / s ** a, r["curves"]["t"], r["curves"][q]) for r in rr], axis=0)
                              for s, rr in groups.items()])
            level = float(np.mean(means))
            out[k] += float(np.mean(np.var(means, axis=0))) / level ** 2 if level != 0 else math.nan
    return out


def fit_by_collapse(runs, quantities=("removed_mass", "max_settlement"), alphas=ALPHA_GRID,
                    n_boot=N_BOOT, seed=0, max_scale=None) -> CollapseFit:
    """Alpha minimising the spread of the rungs' mean curves in paper time, with a
    bootstrap standard error. ``max_scale``: leave out rungs coarser than this."""
    alphas = np.asarray(alphas, float)
    flow = [r for r in _flowing(runs) if max_scale is None or r["scale"] <= max_scale]
    groups = {}
    for r in flow:
        groups.setdefault(r["scale"], []).append(r)
    if len(groups) < 3:
        return CollapseFit(alpha=math.nan, se=math.nan, window_s=math.nan, spread=[], alphas=[], spread_at={},
                           rungs=sorted(groups), n_runs={f"{s:g}": len(rr) for s, rr in groups.items()}, boot=[],
                           quantities=list(quantities))
    window = _window(flow, alphas)
    spread = collapse_spread(flow, quantities, alphas, window, groups)
    best = float(alphas[int(np.nanargmin(spread))])
    rng = np.random.default_rng(seed)
    boot = []
    for _ in range(n_boot):
        g = {s: [rr[i] for i in rng.integers(0, len(rr), len(rr))] for s, rr in groups.items()}
        sp = collapse_spread(flow, quantities, alphas, window, g)
        boot.append(float(alphas[int(np.nanargmin(sp))]))
    at = {f"{a:g}": float(spread[int(np.argmin(np.abs(alphas - a)))]) for a in (1.0, 1.25, 1.5, best, 2.0)}
    return CollapseFit(alpha=best, se=float(np.std(boot, ddof=1)) if len(boot) > 1 else math.nan,
                       window_s=window, spread=[float(v) for v in spread], alphas=[float(a) for a in alphas],
                       spread_at=at, rungs=sorted(groups), n_runs={f"{s:g}": len(rr) for s, rr in groups.items()},
                       boot=boot, quantities=list(quantities))
