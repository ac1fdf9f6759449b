"""A leakage case (paper Table 3): open the pipe, let sand erode into it, measure.

The run starts from the equilibrated bed (its complete engine state, so contact forces
and history are those of equilibrium), opens an opening of width W at the pipe crown
(or where the case's defect_angle and extra_defects put its openings),
switches local damping off (contact viscous damping stays on) and couples the seepage
field when the water table is above the crown. A scene without water builds no mesh
and solves nothing.

Observers run at fixed global steps, in this order: seepage coupling, measurements
(time series, snapshots), checkpoint, stop. Because every observer is tied to the global
step and the checkpoint holds the engine, the coupling and the recorder, a run killed at
any point and resumed from its newest checkpoint writes the same artefact as one that
never stopped (same thread count).

On SIGTERM or SIGINT (``leakdem.interrupt``) the run stops at its next safe step: after
a kernel call cut short by a neighbour-list rebuild (where no observer is due), or after
the finest observer (every seepage check of a case with water, every output sample of a
dry one), so within one output interval at most and without an extra kernel call (the
result is that of a run without the poll). It writes a checkpoint of that step and ends
there (``Interrupted``); a resumed run repeats no step. A checkpoint that cannot be
read (cut short by a crash or a full disk) is skipped, and removed, for the one before
it; the two newest are kept.

Here: the case's setup, run, observers, checkpoints and summary (``CaseRun``). Elsewhere:
the case's parameters, seepage model included, ``leakdem.config`` (built when the profile
loads); what is recorded ``scenes.recorder``; the artefact's layout ``artefacts.case``;
the ``case`` subcommand ``leakdem.cli``.
"""
from __future__ import annotations

import hashlib
import json
import logging
import math
import resource
import time
from dataclasses import asdict
from pathlib import Path

import h5py
import numpy as np

from .. import interrupt
from .. import measure as ms
from ..artefacts import CASE, CASE_CHECKPOINT, open_artefact
from ..artefacts.case import read_coupling_state, write_case_artefact, write_coupling_state
from ..config import RunConfig, paper_timestep, seepage_params
from ..dem import Simulation
from ..errors import ConfigError, RunFailedError
from ..io import KERNEL_DIGEST, WriteError, atomic_h5, provenance
from .bed import load_bed_state, scene_materials
from .recorder import SERIES, Recorder

log = logging.getLogger(__name__)

KIND = CASE  # the artefact kinds
CHECKPOINT_KIND = CASE_CHECKPOINT


class _Unreadable(Exception):
    """A checkpoint file that cannot be read back (cut short, corrupt)."""


def _why(exc) -> str:
    """The reason in a refusal of ``open_artefact`` (what follows 'expected ...; ')."""
    if isinstance(exc, ConfigError):
        why = str(exc.allowed).split("; ", 1)[-1]
        inner = "it cannot be read ("
        return why[len(inner):-1] if why.startswith(inner) and why.endswith(")") else why
    return str(exc)


def case_fingerprint(run: RunConfig, case, bed_path) -> str:
    """Hash of everything a case's result depends on (guards resuming a foreign checkpoint)."""
    with h5py.File(bed_path, "r") as f:
        bed_id = f.attrs.get("config_json", "") + str(f.attrs.get("seed", ""))
    spec = asdict(case)
    if case.crown_only:  # a crown case keeps the fingerprint it had before defects had positions
        spec.pop("defect_angle")
        spec.pop("extra_defects")
    payload = json.dumps({"scene": run.scene.to_dict(), "leakage": asdict(run.leakage),
                          "seepage": asdict(run.seepage), "case": spec, "bed": bed_id},
                         sort_keys=True, default=str)
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


class CaseRun:
    """Set up, run, checkpoint, resume and write one leakage case."""

    def __init__(self, run: RunConfig, case_name: str, bed_path, out_path, work_dir=None,
                 progress: bool = True, replicate: int = 0, contact_record: dict | None = None):
        if case_name not in run.cases:
            raise ConfigError("case", case_name, f"one of the configured cases {sorted(run.cases)}")
        self.run = run
        self.case_name = case_name
        self.case = run.cases[case_name]
        self.bed_path = Path(bed_path)
        self.out_path = Path(out_path)
        self.work_dir = Path(work_dir) if work_dir else self.out_path.with_suffix(".work")
        self.progress = progress
        if not (isinstance(replicate, int) and replicate >= 0):
            raise ConfigError("replicate", replicate, "an integer >= 0")
        self.replicate = replicate
        sc = run.scene
        c = sc.contact
        # Where the contact micro-parameters came from (the calibration artefact or Table 2).
        self.contact_record = contact_record if contact_record is not None else {
            "source": c.source, "friction": c.friction, "rolling_friction": c.rolling_friction,
            "stiffness_ratio": c.stiffness_ratio}
        self.width = run.opening_width(self.case)
        d = sc.particles.mean_diameter
        lk = run.leakage
        if self.width < lk.jam_ratio * d:
            log.warning("case %s: the opening (%.3g m) is %.2f mean diameters wide, below leakage.jam_ratio = %g: "
                        "arches jam openings this narrow (benchmarks/bench_jamming.py), so jamming rather "
                        "than erosion is likely to govern this run", case_name, self.width, self.width / d,
                        lk.jam_ratio)
        # Every case's parameters, seepage model included, were built when the profile was
        # loaded (RunConfig.from_dict), so a bad value has already been refused by its key.
        # Fail on a missing or foreign bed before any work.
        self.sim0 = load_bed_state(self.bed_path, expect_scale=sc.particles.particle_scale)
        # A realisation is its own packing: replicate k runs on the bed of seed bed.seed + k.
        with h5py.File(self.bed_path, "r") as fb:
            bed_seed = int(fb.attrs.get("seed", -1))
        if bed_seed != run.bed_seed(replicate):
            raise ConfigError("bed", str(self.bed_path),
                              f"the bed of replicate {replicate}, generated with seed {run.bed_seed(replicate)} "
                              f"(bed.seed + replicate; `leakdem bed --seed {run.bed_seed(replicate)}`); this bed "
                              f"has seed {bed_seed}")
        # The case runs on the bed's contact model: it must be this run's material.
        bm = self.sim0.model
        c0 = scene_materials(sc).models[0]  # the contact section, or the bottom layer's own material
        differ = [k for k in ("e_star", "stiffness_ratio", "friction", "rolling_friction", "poisson_ratio")
                  if not math.isclose(getattr(bm, k), getattr(c0, k), rel_tol=1e-12, abs_tol=1e-15)]
        if bm.law != c.law:
            differ.insert(0, "law")
        if differ:
            raise ConfigError("bed artefact", str(self.bed_path),
                              "a bed of this run's contact micro-parameters (it differs in "
                              + ", ".join(f"{k}: {getattr(bm, k)!r} there, {getattr(c0, k)!r} here" for k in differ)
                              + f"; contact.source = {c.source})")
        # A ground with per-layer contact: the bed must carry this run's material per layer.
        mine = scene_materials(sc)
        theirs = self.sim0.materials
        if mine.n > 1 and (theirs.n != mine.n or any(
                not math.isclose(getattr(t, k), getattr(m, k), rel_tol=1e-12, abs_tol=1e-15)
                for t, m in zip(theirs.models, mine.models)
                for k in ("e_star", "stiffness_ratio", "friction", "rolling_friction", "poisson_ratio",
                          "normal_damping", "shear_damping"))):
            raise ConfigError("bed artefact", str(self.bed_path),
                              f"a bed of this run's {mine.n} layer materials (particles.layers[*].contact); "
                              f"it has {theirs.n} material(s) of other values")
        self.fingerprint = case_fingerprint(run, self.case, self.bed_path) + f"-r{replicate}"
        from ..io import git_revision, run_digest
        self._revision = git_revision()
        self._run_digest = run_digest()
        # Seconds per equivalent paper step: the paper-style step, shortened by the time
        # scaling of scaled openings (1 without it).
        self.time_factor = run.time_factor()
        self.paper_dt = paper_timestep(sc) / self.time_factor

    def _setup(self):
        sc = self.run.scene
        sim = self.sim0
        sim.set_local_damping(0.0)
        sim.timestep_safety = sc.dem.timestep_safety
        sim.set_timestep(None)
        # The openings where the case puts them (one at the crown: the paper's scene).
        openings = [(self.width, self.case.defect_angle)] + self.run.openings(self.case)[1:]
        sim.set_pipe_openings("pipe", openings, wall_thickness=sc.geometry.pipe_wall_thickness)
        sim.reset_clock()
        sim.removed = {k: [] for k in sim.removed}
        coupling = None
        params = seepage_params(self.run, self.case, self.width)
        if params.active:
            from ..seepage import SeepageCoupling
            coupling = SeepageCoupling(params, self.work_dir / "mesh")
        return sim, coupling

    def _checkpoints(self):
        if not self.work_dir.exists():
            return []
        return sorted(self.work_dir.glob("checkpoint_*.h5"))

    def _own_checkpoints(self, unreadable=None):
        """The checkpoints in the work dir that this very case wrote (same fingerprint:
        config, bed, case and replicate; the same run code: run digest and kernel digest,
        or the git revision for a checkpoint older than the run digest) and whose
        attributes can be read, newest first. Others are skipped with a log line;
        ``unreadable(path, why)``, when given, is told of each that cannot be read."""
        for path in reversed(self._checkpoints()):
            try:
                with open_artefact(path, CHECKPOINT_KIND, "checkpoint") as f:
                    mine = f.attrs.get("fingerprint") == self.fingerprint
                    if "run_digest" in f.attrs:
                        same_code = f.attrs["run_digest"] == self._run_digest
                    else:
                        same_code = f.attrs.get("git_revision", self._revision) == self._revision
                    same_code = same_code and f.attrs.get("kernel_digest", KERNEL_DIGEST) == KERNEL_DIGEST
            except (ConfigError, OSError) as exc:
                why = _why(exc)
                if unreadable is not None:
                    unreadable(path, why)
                else:
                    log.warning("checkpoint %s cannot be read, skipped (%s)", path.name, why)
                continue
            if mine and same_code:
                yield path
            else:
                log.info("checkpoint %s is %s, not resumed", path.name,
                         "of other settings" if not mine else "of other run code (run or kernel digest)")

    def own_checkpoint(self):
        """The newest checkpoint in the work dir that this very case wrote (same
        fingerprint: config, bed, case and replicate; same run code) and that can
        be read; None when there is none. Others are skipped with a log line."""
        return next(self._own_checkpoints(), None)

    def _checkpoint_path(self, step: int) -> Path:
        return self.work_dir / f"checkpoint_{int(step):012d}.h5"

    def _resume_point(self, resume, coupling, snap_steps):
        """The state to continue from: ``(sim, recorder, timings, path)`` of the newest
        checkpoint that can be read back (``resume`` True: the newest of the work dir,
        refused when it is another case's; ``"auto"``: this case's own), or None. A
        checkpoint that cannot be read is skipped for the one before it and removed."""
        def skip(path, why):
            log.warning("checkpoint %s cannot be read (%s): skipped for the one before it, and removed", path, why)
            path.unlink(missing_ok=True)

        candidates = self._own_checkpoints(skip) if resume == "auto" else reversed(self._checkpoints())
        fresh = coupling.state() if coupling is not None else None  # undone if a file fails half-read
        for path in candidates:
            try:
                loaded = self._load_checkpoint(path, coupling, snap_steps)
            except _Unreadable as exc:
                skip(path, exc)
                if coupling is not None:
                    coupling.restore(fresh)
                continue
            return (*loaded, path)
        return None

    def execute(self, resume=False) -> dict:
        """Run the case to the end and write the artefact; returns a summary.

        ``resume``: False starts afresh; True continues from the newest checkpoint in the
        work dir (refused when it is another case's); ``"auto"`` continues from this
        case's own newest valid checkpoint when there is one (``own_checkpoint``) and
        starts afresh otherwise - what a retried workflow job does."""
        if resume not in (False, True, "auto"):
            raise ConfigError("resume", resume, "False, True or 'auto'")
        t_wall0 = time.perf_counter()
        self.work_dir.mkdir(parents=True, exist_ok=True)
        sim, coupling = self._setup()
        interrupt.reinstall()  # meshing with gmsh reset SIGTERM's handler to the default
        duration = self.run.duration(self.replicate)
        out_every = max(1, int(round(self.run.leakage.output_interval / sim.dt)))
        # A whole number of output intervals, so the last sample is the end.
        n_total = out_every * int(math.ceil(duration / sim.dt / out_every))
        ckpt_every = max(out_every, int(round(self.run.leakage.checkpoint_interval / sim.dt)))
        check_every = 1
        if coupling is not None:
            cp = coupling.params
            check_every = (math.gcd(cp.coupling_interval, cp.porosity_check_interval)
                           if cp.porosity_tol else cp.coupling_interval)
        n_snap = self.run.leakage.snapshots
        snap_steps = sorted({int(round(k * n_total / (n_snap - 1) / out_every)) * out_every for k in range(n_snap)})
        snap_steps[-1] = n_total
        timings = {"seepage": 0.0, "measure": 0.0, "checkpoint": 0.0}
        recorder = None
        point = self._resume_point(resume, coupling, snap_steps) if resume else None
        if point is not None:
            sim, recorder, timings, path = point
            log.info("resumed from %s at step %d (t = %.3f s)", path.name, sim.step, sim.time)
        else:
            for old in self._checkpoints():
                old.unlink()
            if coupling is not None:
                t0 = time.perf_counter()
                p = sim.p
                p.ext_fx[:], p.ext_fz[:] = coupling.update(p.x, p.z, p.r, p.alive, step=0)
                timings["seepage"] += time.perf_counter() - t0
            recorder = Recorder(self.run, sim, coupling, self.paper_dt, snap_steps, case=self.case)
            recorder(sim)
        self.sim = sim

        def couple(s):
            if coupling is None:
                return
            t0 = time.perf_counter()
            p = s.p
            if coupling.should_update(s.step, p.x, p.z, p.r, p.alive):
                p.ext_fx[:], p.ext_fz[:] = coupling.update(p.x, p.z, p.r, p.alive, step=s.step)
            timings["seepage"] += time.perf_counter() - t0

        def measure_(s):
            t0 = time.perf_counter()
            recorder(s)
            timings["measure"] += time.perf_counter() - t0

        saved = []  # the steps whose checkpoints this run wrote

        def save(s):
            # A blow-up not yet caught by the periodic energy check must not become the
            # newest checkpoint (the two newest are kept; the older good one would go).
            s.check_energy()
            t0 = time.perf_counter()
            try:
                self._save_checkpoint(s, recorder, coupling, timings)
            except WriteError as exc:
                before = [c for c in self._checkpoints() if c != self._checkpoint_path(s.step)]
                raise WriteError(exc.path, exc.cause, (
                    f"no partial checkpoint is left; the previous checkpoint {before[-1]} is kept: once there is "
                    f"room, the same command with --auto-resume (or --resume --work-dir {self.work_dir}) continues "
                    f"from it" if before else "no partial checkpoint is left; no earlier checkpoint exists")) from exc
            saved.append(s.step)
            timings["checkpoint"] += time.perf_counter() - t0

        def checkpoint(s):
            if s.step < n_total:
                save(s)

        def stop(s, boundary=True):
            # As an observer: last at its step, after the step's coupling, samples and
            # checkpoint. Between two kernel calls (``boundary`` False: a call that ended
            # early for a neighbour-list rebuild): only at a step no observer is due at.
            sig = interrupt.requested()
            if sig is None or s.step >= n_total:
                return
            if not boundary and any(s.step % interval == 0 for interval in intervals):
                return
            if not saved or saved[-1] != s.step:
                save(s)
            path = self._checkpoint_path(s.step)
            raise interrupt.Interrupted(sig, (
                f"case {self.case_name} stopped at step {s.step} of {n_total} (t = {s.time:.6g} s); checkpoint "
                f"{path} written: the same command with --auto-resume (or --resume --work-dir {self.work_dir}) "
                f"continues from it"))

        observers = [(out_every, measure_), (ckpt_every, checkpoint)]
        if coupling is not None:
            observers.insert(0, (check_every, couple))
        intervals = [interval for interval, _ in observers]
        # A stop request is polled only where the run already pauses between kernel calls
        # (after the finest observer, and after a kernel call cut short by a rebuild), so
        # the chunks of kernel calls, and with them the result, are those of a run without.
        observers.append((min(intervals), stop))
        bar = None
        if self.progress:
            from tqdm import tqdm
            bar = tqdm(total=n_total, initial=sim.step, unit="step", mininterval=5.0,
                       desc=f"case {self.case_name}", smoothing=0.1, dynamic_ncols=False, ncols=100)

        def progress(done):
            if bar is not None:
                bar.update(done)
            if interrupt.requested() is not None:
                stop(sim, boundary=False)

        t_run0 = time.perf_counter()
        try:
            sim.run(n_total - sim.step, observers=observers, progress=progress)
        except RunFailedError as exc:
            kept = self._checkpoints()
            log.error("case %s failed at step %d (t = %.4g s): %s; %s", self.case_name, sim.step, sim.time, exc,
                      f"last good checkpoint kept: {kept[-1]} (continue with --resume --work-dir {self.work_dir})"
                      if kept else "no checkpoint was reached yet")
            raise
        finally:
            if bar:
                bar.close()
        run_seconds = time.perf_counter() - t_run0
        timings["dem"] = run_seconds - timings["seepage"] - timings["measure"] - timings["checkpoint"]
        try:
            summary = self._write(sim, recorder, coupling, timings, n_total, duration,
                                  time.perf_counter() - t_wall0)
        except WriteError as exc:
            kept = self._checkpoints()
            raise WriteError(exc.path, exc.cause, exc.detail + (
                f"; the case's checkpoints stay in {self.work_dir}: once there is room, the same command with "
                f"--auto-resume continues from the newest ({kept[-1].name})" if kept else "")) from exc
        for old in self._checkpoints():
            old.unlink()
        return summary

    # ------------------------------------------------------------------ checkpoints
    def _save_checkpoint(self, sim, recorder, coupling, timings):
        path = self._checkpoint_path(sim.step)
        with atomic_h5(path) as f:
            f.attrs["kind"] = CHECKPOINT_KIND
            f.attrs["fingerprint"] = self.fingerprint
            f.attrs["git_revision"] = self._revision
            f.attrs["run_digest"] = self._run_digest
            f.attrs["kernel_digest"] = KERNEL_DIGEST
            f.attrs["timings_json"] = json.dumps(timings)
            sim.write_state(f.create_group("state"))
            recorder.write(f.create_group("recorder"))
            write_coupling_state(f.create_group("coupling"), coupling)
        for old in self._checkpoints()[:-2]:  # keep the two newest
            old.unlink()

    def _load_checkpoint(self, path, coupling, snap_steps):
        """``(sim, recorder, timings)`` from a checkpoint; ``_Unreadable`` when the file
        cannot be read back, ``ConfigError`` when it is another case's."""
        try:
            f = open_artefact(path, CHECKPOINT_KIND, "checkpoint")
        except ConfigError as exc:
            if exc.value == str(path) and Path(path).is_file():
                raise _Unreadable(_why(exc)) from None
            raise
        with f:
            if f.attrs.get("fingerprint") != self.fingerprint:
                raise ConfigError("checkpoint", str(path),
                                  "a checkpoint of this case's configuration (its config or bed differs); "
                                  "rerun without --resume")
            try:
                return self._read_checkpoint(f, coupling, snap_steps)
            except (OSError, KeyError, ValueError, TypeError) as exc:
                raise _Unreadable(f"{type(exc).__name__}: {exc}") from None

    def _read_checkpoint(self, f, coupling, snap_steps):
        sim = Simulation.read_state(f["state"])
        timings = json.loads(f.attrs["timings_json"])
        read_coupling_state(f["coupling"], coupling)
        recorder = Recorder.__new__(Recorder)
        rec_new = Recorder(self.run, self.sim0, coupling, self.paper_dt, snap_steps, case=self.case)
        recorder.__dict__.update(rec_new.__dict__)
        recorder.surface_x = f["recorder/surface/x"][()]
        recorder.h0 = f["recorder/surface/h0"][()]
        recorder.counts0 = f["recorder/fabric/counts0"][()]
        recorder.restore(f["recorder"])
        return sim, recorder, timings

    # ------------------------------------------------------------------ artefact
    def _write(self, sim, recorder, coupling, timings, n_total, duration, wall):
        run = self.run
        g = run.scene.geometry
        d = run.scene.particles.mean_diameter
        ser = {k: np.asarray(v, float) for k, v in recorder.series.items()}
        thr = run.leakage.settlement_threshold_diameters * d
        stages = ms.detect_stages(ser["t"], ser["max_settlement"], ser["removed_mass"],
                                  s_threshold=thr, ref_span=max(duration / 10.0, 2 * run.leakage.output_interval))
        shoulder = np.fmax(ser["shoulder_left_szz"], ser["shoulder_right_szz"])
        lead = ms.lead_time(ser["t"], shoulder, ser["t"], ser["max_settlement"], s_threshold=thr,
                            rise=run.leakage.surge_rise)
        final_h = recorder.h0 - recorder.surface_s[-1]
        flanks = ms.flank_angles(recorder.surface_x, final_h, h_ref=float(np.nanmean(recorder.h0)),
                                 x_axis=recorder.axis_x, axis_window=0.25 * g.width)  # the defect's vertical
        removed = sim.removed_log()
        eroded = removed["kind"] == 1
        p = sim.p
        mass_now = float(p.m[p.alive].sum())
        summary = {
            "case": self.case_name, "defect_width": self.width,
            "defect_width_paper": self.case.defect_width, "gwl": self.case.gwl,
            "defect_angle": self.case.defect_angle,
            # every opening, the main one first: [[model width m, angle deg], ...]
            "defects_json": json.dumps([[w, a] for w, a in self.run.openings(self.case)]),
            "steps": int(sim.step), "dt": sim.dt, "paper_dt": self.paper_dt,
            "paper_steps": sim.time / self.paper_dt, "duration": sim.time,
            "removed_count": int(eroded.sum()), "removed_mass": float(removed["mass"][eroded].sum()),
            "escaped_count": int((removed["kind"] == 2).sum()),
            "mass_balance_error": (mass_now + float(removed["mass"].sum()) - recorder.mass0) / recorder.mass0,
            "max_settlement": float(ser["max_settlement"][-1]),
            "eroded": bool(eroded.any()),
            # No particle eroded in the last quarter of the run: jammed by an arch, or
            # nothing left to erode.
            "flow_arrested": bool(not (eroded & (removed["time"] > 0.75 * sim.time)).any()),
            "wall_seconds": wall, "n_particles_initial": int(round(recorder.mass0 / float(np.mean(p.m)))),
            "particle_steps": int(sim.particle_steps),
            # Peak resident memory of this process (Linux reports KiB).
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        }
        conf = {"scene": run.scene.to_dict(), "leakage": asdict(run.leakage),
                "seepage": asdict(run.seepage), "case": asdict(self.case), "case_name": self.case_name}
        with h5py.File(self.bed_path, "r") as fb:
            seed = int(fb.attrs.get("seed", -1))
        attrs = {**provenance(conf, seed), "fingerprint": self.fingerprint,
                 "contact_json": json.dumps(self.contact_record, sort_keys=True), "replicate": self.replicate,
                 "particle_scale": run.scene.particles.particle_scale, "timings_json": json.dumps(timings),
                 "time_factor": self.time_factor,
                 "step_time_mapping": (
                     f"1 step = {sim.dt:.6g} s here; paper-style timestep "
                     f"{self.paper_dt * self.time_factor:.6g} s (0.8 x the critical step of the "
                     f"paper's smallest disk), time scaling x{self.time_factor:.4g} "
                     f"(leakage.time_scaling = {run.leakage.time_scaling}), so {sim.time:.4g} s here = "
                     f"{sim.time / self.paper_dt:.4g} PFC steps of the paper"),
                 **summary}
        stage_attrs = {
            "t_onset": stages.t_onset, "t_slow": stages.t_slow, "t_collapse": stages.t_collapse,
            "t_surge": lead.t_surge, "t_settle": lead.t_settle, "lead_time": lead.lead,
            "criteria": (
                f"onset: first eroded particle; slow settlement: max surface settlement >= {thr:.3g} m "
                f"({run.leakage.settlement_threshold_diameters} mean diameters); collapse: settlement rate "
                f"above 3 x its slow-stage median; surge: shoulder stress {100 * run.leakage.surge_rise:.0f} % "
                f"above its value at the start")}
        pit_attrs = {"angle_left": flanks.left.angle, "angle_right": flanks.right.angle,
                     "angle_mean": flanks.angle_mean, "x_bottom": flanks.x_bottom, "z_bottom": flanks.z_bottom}
        write_case_artefact(self.out_path, attrs, recorder, removed, stage_attrs, pit_attrs,
                            recorder.surface_x, final_h)
        log.info("case %s: %d steps, %.3g s simulated, %d particles eroded (%.3g kg/m), max settlement "
                 "%.3g m, %.1f s wall", self.case_name, sim.step, sim.time, summary["removed_count"],
                 summary["removed_mass"], summary["max_settlement"], wall)
        return summary


def run_case(run: RunConfig, case_name, bed_path, out_path, resume=False, work_dir=None, progress=True,
             replicate=0, contact_record=None):
    """Run one case end to end; see ``CaseRun``."""
    return CaseRun(run, case_name, bed_path, out_path, work_dir=work_dir, progress=progress,
                   replicate=replicate, contact_record=contact_record).execute(resume)


__all__ = ["CaseRun", "run_case", "seepage_params", "case_fingerprint", "Recorder", "SERIES", "KIND"]
