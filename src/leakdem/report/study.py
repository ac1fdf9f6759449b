"""Read-only access to a profile's artefacts: the bed, the shear fit and the cases.

``Study`` groups the case artefacts the way the paper compares them: a *baseline*
(the most common opening with the most common water level; case 2 of Table 3), the
*W series* (every opening at the baseline water level, Figures 12-15) and the *GWL
series* (every water level at the baseline opening, Figures 16-18). Cases with equal
settings share an artefact and count once. With several replicates the first one
(replicate 0) is used for figures and claims.

Missing groups or datasets raise :class:`Missing`, so a figure or claim that needs
them can say what is missing instead of failing.
"""
from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from .. import defects
from ..artefacts import open_artefact
from ..errors import ConfigError

__all__ = ["Missing", "Run", "Study", "artefact_geometry", "parse_case_args"]


# The jam verdict's window (s after the opening), as in leakdem.studies.crown_jam.
JAM_WINDOW_S = 0.5


class Missing(LookupError):
    """An input a figure or claim needs is absent; the message says which."""


class NotApplicable(Missing):
    """A claim or figure that does not apply to this scene (e.g. the paper's crown-opening
    claims when no case has its one opening at the crown); the message says why."""


def _attrs(obj) -> dict:
    out = {}
    for k, v in obj.attrs.items():
        if isinstance(v, bytes):
            v = v.decode()
        elif isinstance(v, np.generic):
            v = v.item()
        out[k] = v
    return out


def _open(path, kind):
    path = Path(path)
    if not path.exists():
        raise Missing(f"artefact {path} does not exist")
    return open_artefact(path, kind)


@dataclass
class Run:
    """One case artefact and the case names that share it."""

    path: Path
    names: list = field(default_factory=list)
    replicate_paths: list = field(default_factory=list)

    def __post_init__(self):
        self.path = Path(self.path)
        with _open(self.path, "leakdem-case") as f:
            self.attrs = _attrs(f)
        self._cache = {}

    # ---- identity ------------------------------------------------------------------
    @property
    def label(self) -> str:
        return "case " + " = ".join(self.names)

    @property
    def W(self) -> float:
        """Opening at the paper's scale (m)."""
        return float(self.attrs.get("defect_width_paper", self.attrs.get("defect_width", math.nan)))

    @property
    def W_model(self) -> float:
        return float(self.attrs.get("defect_width", math.nan))

    @property
    def defect_angle(self) -> float:
        """Where the (main) opening is (deg from the crown, positive towards +x); 0 for
        artefacts written before openings had positions."""
        return float(self.attrs.get("defect_angle", 0.0))

    @property
    def defects(self) -> list:
        """Every opening ``[(model width m, angle deg), ...]``, the main one first."""
        raw = self.attrs.get("defects_json")
        return [tuple(d) for d in json.loads(raw)] if raw else [(self.W_model, self.defect_angle)]

    @property
    def crown_only(self) -> bool:
        """One opening, at the crown: the paper's scene, which its claims are about."""
        return len(self.defects) == 1 and self.defect_angle == 0.0

    def axis(self, g: dict) -> tuple[float, float]:
        """``(x, z)`` of the vertical the pit and its shoulders are measured about
        (``leakdem.defects.defect_axis``: the crown for the paper's cases)."""
        return defects.defect_axis(g["pipe_x"], g["pipe_z"], 0.5 * g["pipe_diameter"], self.defect_angle)

    @property
    def gwl(self) -> float:
        return float(self.attrs.get("gwl", math.nan))

    @property
    def water(self) -> bool:
        return self.gwl > 0

    @property
    def paper_dt(self) -> float:
        return float(self.attrs.get("paper_dt", math.nan))

    def full_duration(self) -> float:
        """The whole leakage its case was set to run (s): the first realisation's, which
        leakage.replicate_duration does not cut short; NaN where the config does not say."""
        c = self.config()
        lk = c.get("leakage") or {}
        particles = (c.get("scene") or c).get("particles") or {}
        base = float(lk.get("duration", 0.0) or 0.0)
        if base <= 0:  # paper_dt maps one paper step to this run's seconds, time scaling included
            return float(lk.get("paper_steps", math.nan)) * self.paper_dt
        if lk.get("scale_opening_with_particles", True) and lk.get("time_scaling", "none") in ("beverloo", "power"):
            exponent = 1.5 if lk.get("time_scaling") == "beverloo" else float(lk.get("time_exponent", 1.5))
            base /= float(particles.get("particle_scale", self.attrs.get("particle_scale", 1.0))) ** exponent
        return base

    def smoothing_window(self) -> float:
        """The horizon's moving-average window (s) for this run: that of its case's whole
        leakage, so a realisation that stopped early (leakage.replicate_duration) is
        smoothed as its first realisation is."""
        from .horizon import smoothing_window
        t = self.series("t")
        full = self.full_duration()
        span = float(t[-1] - t[0]) if t.size > 1 else 0.0
        return smoothing_window(np.array([0.0, max(span, full)]) if math.isfinite(full) else t)

    @property
    def seed(self) -> int:
        """Seed of the bed (the packing) this realisation ran on; -1 if not recorded."""
        return int(self.attrs.get("bed_seed", self.attrs.get("seed", -1)))

    def opening_jammed(self, window_s: float = JAM_WINDOW_S) -> bool:
        """Whether the opening jammed at once: no grain eroded in the second half of the
        first ``window_s`` after the opening (docs/manual/jamming.md: a grain that is not held
        falls a diameter in ~0.1 s, so a quarter second without one is an arch that holds).
        A run shorter than the window is judged on its own length."""
        t = self.data("removed/t") if self.has("removed/t") else np.zeros(0)
        kind = self.data("removed/kind") if self.has("removed/kind") else np.zeros(0, int)
        w = min(window_s, float(self.series("t")[-1]))
        late = (kind == 1) & (t > 0.5 * w) & (t <= w)
        return not bool(late.any())

    def config(self) -> dict:
        try:
            return json.loads(self.attrs.get("config_json", "{}"))
        except json.JSONDecodeError:
            return {}

    # ---- data ----------------------------------------------------------------------
    def has(self, path: str) -> bool:
        with h5py.File(self.path, "r") as f:
            return path in f

    def data(self, path: str) -> np.ndarray:
        """A dataset, e.g. ``series/max_settlement`` (cached)."""
        if path not in self._cache:
            with h5py.File(self.path, "r") as f:
                if path not in f:
                    raise Missing(f"{self.path.name} has no dataset /{path}")
                self._cache[path] = np.asarray(f[path][()])
        return self._cache[path]

    def series(self, name: str) -> np.ndarray:
        return np.asarray(self.data(f"series/{name}"), dtype=float)

    def group_attrs(self, group: str) -> dict:
        with h5py.File(self.path, "r") as f:
            if group not in f:
                raise Missing(f"{self.path.name} has no group /{group}")
            return _attrs(f[group])

    def snapshots(self) -> list[dict]:
        """``[{'name': '00', 't': s, 'label': ..., 'paper_step': ...}, ...]`` in order."""
        with h5py.File(self.path, "r") as f:
            if "snapshots" not in f:
                raise Missing(f"{self.path.name} has no /snapshots")
            out = []
            for name in sorted(f["snapshots"]):
                a = _attrs(f["snapshots"][name])
                a["name"] = name
                out.append(a)
        if not out:
            raise Missing(f"{self.path.name} has no snapshots")
        return out

    def snapshot(self, name: str, *datasets: str) -> dict:
        out = {}
        with h5py.File(self.path, "r") as f:
            g = f.get(f"snapshots/{name}")
            if g is None:
                raise Missing(f"{self.path.name} has no /snapshots/{name}")
            for d in datasets:
                if d not in g:
                    raise Missing(f"{self.path.name} snapshot {name} has no {d}")
                out[d] = np.asarray(g[d][()])
        return out

    def final(self, name: str, fraction: float = 0.0) -> float:
        """Last value of a series, or the mean of its last ``fraction`` of samples."""
        y = self.series(name)
        if y.size == 0:
            raise Missing(f"{self.path.name}: /series/{name} is empty")
        if fraction <= 0:
            return float(y[-1])
        n = max(1, int(round(fraction * y.size)))
        return float(np.nanmean(y[-n:]))


    # ---- the state at a time t (s): every claim is read at an evaluation horizon ----
    def sample_index(self, t: float) -> int:
        """The last sample at or before ``t`` (the first if ``t`` precedes it)."""
        ts = self.series("t")
        return max(0, int(np.searchsorted(ts, t + 1e-9 * max(1.0, abs(t)), side="right")) - 1)

    def at(self, name: str, t: float) -> float:
        """A series interpolated at ``t``."""
        return float(np.interp(t, self.series("t"), self.series(name)))

    def until(self, name: str, t: float):
        """``(t, y)`` of a series up to and including ``t``."""
        k = self.sample_index(t) + 1
        return self.series("t")[:k], self.series(name)[:k]

    def surface_at(self, t: float):
        """``(x, h, h0)``: surface bin centres, surface height at ``t`` and at the start (m)."""
        k = self.sample_index(t)
        x, h0, s = self.data("surface/x"), self.data("surface/h0"), np.atleast_2d(self.data("surface/s"))
        return x, h0 - s[k], h0

    def fabric_at(self, t: float, window: str = ""):
        """``(edges, counts0, counts)`` of a fabric window at ``t`` (``""``: leakage.fabric_region;
        ``"domain"``, ``"figure11"``)."""
        suffix = f"_{window}" if window else ""
        k = self.sample_index(t)
        counts = np.atleast_2d(self.data(f"fabric/counts{suffix}"))
        return self.data("fabric/edges"), self.data(f"fabric/counts0{suffix}").astype(float), counts[k].astype(float)

    def stress_at(self, t: float):
        """``(x, z, szz)``: the vertical-stress map (Pa) of the sample at ``t``."""
        k = self.sample_index(t)
        return self.data("stress/x"), self.data("stress/z"), np.asarray(self.data("stress/szz")[k], float)

    def fine_stress(self):
        """``(x, z, szz, note)``: the vertical-stress maps of every sample on the fine cells
        (``stress_fine``, leakage.stress_fine_cell; szz [sample, z, x] in Pa). An artefact
        written before the fine map existed gives its ``stress`` map (leakage.stress_cell)
        instead, and ``note`` says so; ``note`` is "" for the fine map."""
        key = ("fine_stress",)
        if key not in self._cache:
            if self.has("stress_fine/szz"):
                out = (self.data("stress_fine/x"), self.data("stress_fine/z"),
                       np.asarray(self.data("stress_fine/szz"), float), "")
            else:
                x = self.data("stress/x")
                cell = float(np.median(np.diff(x))) if x.size > 1 else math.nan
                out = (x, self.data("stress/z"), np.asarray(self.data("stress/szz"), float),
                       f"{self.path.name} has no fine stress map (stress_fine): read on its {cell:.2g} m "
                       "stress cells instead, each cell one circle")
            self._cache[key] = out
        return self._cache[key]

    def geometry(self) -> dict:
        """The box and pipe (m) this run was made with: its config's geometry over the
        defaults. A case artefact keeps it under ``scene``; a bed or a profile at the top."""
        from ..config import GeometryConfig
        import dataclasses
        g = dict(dataclasses.asdict(GeometryConfig()))
        g.update(artefact_geometry(self.config()) or {})
        return g

    def surface0(self) -> float:
        """The mean initial surface height (m): ``surface/h0``, else the box height."""
        if self.has("surface/h0"):
            h0 = np.asarray(self.data("surface/h0"), float)
            if np.isfinite(h0).any():
                return float(np.nanmean(h0))
        return float(self.geometry()["height"])


def artefact_geometry(config: dict) -> dict | None:
    """The ``geometry`` section of an artefact's (or a profile's) config: at the top of a
    profile or a bed's config, under ``scene`` in a case's. None where neither has it."""
    config = config or {}
    g = config.get("geometry")
    if g is None:
        g = (config.get("scene") or {}).get("geometry")
    return g


def parse_case_args(items) -> dict:
    """``['1=a.h5', '2=b.h5', '2=c.h5']`` -> ``{'1': ['a.h5'], '2': ['b.h5', 'c.h5']}``."""
    out = {}
    for item in items or ():
        if "=" not in item:
            raise ConfigError("--case", item, "NAME=ARTEFACT (e.g. 2=results/default/cases/W0.15_gwl4_r0.h5)")
        name, path = item.split("=", 1)
        out.setdefault(name.strip(), []).append(Path(path.strip()))
    return out


class Study:
    """A profile's artefacts. ``cases``: ``{case name: [artefact per replicate]}``."""

    def __init__(self, cases: dict, bed=None, shear=None, config: dict | None = None, calibration=None):
        self.bed = Path(bed) if bed else None
        self.shear = Path(shear) if shear else None
        self.calibration = Path(calibration) if calibration else None
        self.config = config or {}
        self.case_paths = {str(k): [Path(p) for p in v] for k, v in cases.items()}
        runs: dict = {}
        self.missing_cases = {}
        for name, paths in self.case_paths.items():
            if not paths:
                continue
            p = paths[0].resolve()
            if p in runs:
                runs[p].names.append(name)
                continue
            try:
                runs[p] = Run(paths[0], [name], list(paths))
            except Missing as exc:
                self.missing_cases[name] = str(exc)
        self.runs = list(runs.values())
        self._replicates = {}

    # ---- grouping ------------------------------------------------------------------
    def baseline(self) -> Run:
        if not self.runs:
            raise Missing("no case artefacts")
        crown = self.crown_runs()
        if not crown:
            raise NotApplicable("no case has the paper's one opening at the crown (the claims compare "
                                "Table 3's crown cases); " + ", ".join(
                                    f"{r.label}: openings at {', '.join(f'{a:g}' for _, a in r.defects)} deg"
                                    for r in self.runs))
        w = Counter(round(r.W, 9) for r in self._all_names())
        g = Counter(round(r.gwl, 9) for r in self._all_names())
        w0 = max(w, key=lambda k: (w[k], -abs(k - 0.15)))
        g0 = max(g, key=lambda k: (g[k], k))
        for r in crown:
            if round(r.W, 9) == w0 and round(r.gwl, 9) == g0:
                return r
        return crown[0]

    def crown_runs(self) -> list[Run]:
        """The runs of the paper's scene (one opening, at the crown): the ones the claims,
        the W series and the GWL series compare."""
        return [r for r in self.runs if r.crown_only]

    def defect_runs(self) -> list[Run]:
        """The runs with an opening away from the crown, or several (README, Defects away
        from the crown): reported beside the claims, never in the paper's series."""
        return [r for r in self.runs if not r.crown_only]

    def _all_names(self):
        for r in self.crown_runs():
            for _ in r.names:
                yield r

    def replicates(self, run: Run) -> list[Run]:
        """``run`` and its other replicates (independent realisations) that exist; the same
        Run objects on every call, so what one reader computed on them is read again."""
        key = id(run)
        cached = getattr(self, "_replicates", {}).get(key)
        if cached is not None and cached[0] is run:
            return list(cached)
        out = self._new_replicates(run)
        if hasattr(self, "_replicates"):
            self._replicates[key] = out
        return list(out)

    def _new_replicates(self, run: Run) -> list[Run]:
        out = [run]
        for p in run.replicate_paths[1:]:
            if Path(p).resolve() != run.path.resolve() and Path(p).exists():
                try:
                    out.append(Run(p, list(run.names)))
                except Missing:
                    continue
        return out

    def w_series(self) -> list[Run]:
        """Runs at the baseline water level, by increasing opening."""
        b = self.baseline()
        return sorted((r for r in self.crown_runs() if math.isclose(r.gwl, b.gwl)), key=lambda r: r.W)

    def gwl_series(self) -> list[Run]:
        """Runs at the baseline opening, by increasing water level."""
        b = self.baseline()
        return sorted((r for r in self.crown_runs() if math.isclose(r.W, b.W)), key=lambda r: r.gwl)

    # ---- other artefacts -----------------------------------------------------------
    def bed_data(self, *datasets: str) -> dict:
        if self.bed is None:
            raise Missing("no bed artefact given")
        out = {}
        with _open(self.bed, "leakdem-bed") as f:
            out["attrs"] = _attrs(f)
            for d in datasets:
                if d not in f:
                    raise Missing(f"{self.bed.name} has no /{d}")
                out[d] = np.asarray(f[d][()])
        return out

    def shear_summary(self) -> dict:
        if self.shear is None:
            raise Missing("no shear artefact given")
        with _open(self.shear, "leakdem-shear") as f:
            if "summary" not in f:
                raise Missing(f"{self.shear.name} has no /summary")
            out = _attrs(f["summary"])
            out["_file"] = _attrs(f)
        return out

    def calibration_summary(self) -> dict:
        """The direct-shear calibration (kind ``leakdem-calibration``): ``target_deg``,
        ``tol_deg`` (deg), ``knobs``, ``chosen`` (micro-parameters friction,
        rolling_friction, stiffness_ratio), ``phi_deg`` (the angle reached, deg),
        ``c_pa``, ``r2``, ``n_trials``, ``converged`` and ``trials`` (each: the
        micro-parameters, phi_deg, c_pa, r2, peaks in Pa per normal stress)."""
        if self.calibration is None:
            raise Missing("no calibration artefact given")
        if not self.calibration.exists():
            raise Missing(f"artefact {self.calibration} does not exist")
        from ..artefacts.calibration import read_calibration
        from ..config import CALIBRATION_KNOBS
        cal = read_calibration(self.calibration)
        ch = cal["chosen"]
        return {"target_deg": cal["target_deg"], "tol_deg": cal["tol_deg"], "knobs": list(cal["knobs"]),
                "chosen": {k: ch[k] for k in CALIBRATION_KNOBS}, "phi_deg": ch["phi_deg"], "c_pa": ch["c_pa"],
                "r2": ch["r2"], "n_trials": cal["n_trials"], "converged": cal["converged"],
                "trials": cal["trials"], "normal_stresses": cal["normal_stresses"], "path": cal["path"]}

    def geometry(self) -> dict:
        """The box and pipe (m): the config, else the first artefact's config."""
        from ..config import GeometryConfig
        import dataclasses
        g = dict(dataclasses.asdict(GeometryConfig()))
        src = artefact_geometry(self.config)
        if src is None and self.runs:
            src = artefact_geometry(self.runs[0].config())
        if src is None and self.bed is not None and self.bed.exists():
            try:
                src = artefact_geometry(json.loads(self.bed_data()["attrs"].get("config_json", "{}")))
            except (Missing, json.JSONDecodeError):
                src = None
        g.update(src or {})
        return g

    # ---- the variations beyond the paper's series ---------------------------------
    def defect_comparison(self) -> list[Run]:
        """The runs with an opening away from the crown (or several) and, as their
        reference, the crown runs of the same width and water level: the crown ones
        first, then by water level, width and angle. :class:`NotApplicable` without any."""
        dr = self.defect_runs()
        if not dr:
            raise NotApplicable("no case has an opening away from the crown or more than one opening "
                                "(cases.<name>.defect_angle, extra_defects); every case is the paper's crown scene")
        keys = {(round(r.W, 9), round(r.gwl, 9)) for r in dr}
        ref = [r for r in self.crown_runs() if (round(r.W, 9), round(r.gwl, 9)) in keys]
        return (sorted(ref, key=lambda r: (r.gwl, r.W))
                + sorted(dr, key=lambda r: (r.gwl, r.W, r.defect_angle, len(r.defects))))

    def ground_layers(self) -> list[dict]:
        """The bed's ground layers, bottom up (README, Layered ground): each with ``name``,
        ``z_bottom``, ``z_top`` (m, as configured), ``r_min``, ``r_max`` (m), ``density``;
        the index is ``particles/layer`` of the bed and of every case snapshot.
        :class:`NotApplicable` for a uniform bed (its ``layer`` is a picture band)."""
        a = self.bed_data()["attrs"]
        raw = a.get("layers_json")
        if not raw:
            raise NotApplicable(f"the bed {self.bed.name} has no ground layers (particles.layers is empty: "
                                "its particles/layer is a colour band for pictures)")
        return json.loads(raw)

    def layer_interfaces(self) -> tuple[list, list]:
        """``(configured, measured)`` interface heights (m) between the ground layers,
        from the bed report (where the lower layers' share of the solid area crosses one
        half after generation)."""
        self.ground_layers()
        with _open(self.bed, "leakdem-bed") as f:
            rep = _attrs(f["report"]) if "report" in f else {}
        if "layer_interfaces_config" not in rep:
            raise Missing(f"{self.bed.name} has no report/layer_interfaces_config")
        conf = [float(v) for v in np.atleast_1d(rep["layer_interfaces_config"])]
        meas = [float(v) for v in np.atleast_1d(rep.get("layer_interfaces_measured", [math.nan] * len(conf)))]
        return conf, meas

    def eroded_by_layer(self, run: Run):
        """``(t, m)``: the mass eroded into the pipe so far (kg/m) at the run's samples
        ``t`` (s), per ground layer (``m[k]``, layer k), from the removed grains' ids
        (``removed/id``, ``kind`` 1) and the bed's layer of each id. The run must have
        started from this bed (same seed, every removed id in it)."""
        layers = self.ground_layers()
        d = self.bed_data("particles/id", "particles/layer")
        bed_seed = int(d["attrs"].get("seed", -1))
        if run.seed >= 0 and bed_seed >= 0 and run.seed != bed_seed:
            raise Missing(f"{run.path.name} ran on the bed of seed {run.seed}, not on {self.bed.name} "
                          f"(seed {bed_seed}): its removed ids cannot be mapped to layers")
        ids, lay = d["particles/id"].astype(np.int64), d["particles/layer"].astype(np.int64)
        order = np.argsort(ids)
        ids, lay = ids[order], lay[order]
        kind, rid = run.data("removed/kind"), run.data("removed/id").astype(np.int64)
        tr, mr = run.data("removed/t").astype(float), run.data("removed/mass").astype(float)
        er = kind == 1
        rid, tr, mr = rid[er], tr[er], mr[er]
        pos = np.clip(np.searchsorted(ids, rid), 0, max(ids.size - 1, 0))
        if rid.size and (ids.size == 0 or np.any(ids[pos] != rid)):
            raise Missing(f"{run.path.name}: {int(np.sum(ids[pos] != rid))} removed ids are not in {self.bed.name}")
        lr = lay[pos]
        t = run.series("t")
        m = np.zeros((len(layers), t.size))
        o = np.argsort(tr, kind="stable")
        for k in range(len(layers)):
            sel = o[lr[o] == k]
            cum = np.concatenate([[0.0], np.cumsum(mr[sel])])
            # a grain counts from its removal time on (the series' own sampling: t_removed <= t)
            m[k] = cum[np.searchsorted(tr[sel], t + 1e-9 * np.maximum(1.0, np.abs(t)), side="right")]
        return t, m
