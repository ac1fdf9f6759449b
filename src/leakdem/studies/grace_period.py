"""How long a case takes to stop on SIGTERM: the grace period a batch system must give.

A batch system ends a job at its time limit with SIGTERM and kills it a grace period later
(docs/manual/robustness.md, "On a cluster"). This study starts the profile's case with water
(`leakdem case`, one engine thread) on the profile's first bed, sends it SIGTERM once it has
run ``--after`` seconds of wall time, and measures, per repeat:

- the seconds from SIGTERM to the process's exit, and its exit status (143 expected);
- the size of the checkpoint it wrote at that step;
- the seconds to write those datasets again (h5py copy of every object, then fsync), the
  checkpoint's share of the stop.

Each repeat starts from scratch in a folder of its own (no resume). The paper's scale is not
run: the table adds an estimate that scales the measured size and write time with the disk
count (particles x scale^2 at scale 1), labelled as such.

    python -m leakdem.studies.grace_period --config results/default/config.yaml \\
        --bed results/default/bed.h5 --calibration results/default/calibration.h5 \\
        [--case 1] [--after 45 90] [--out results/default/grace_period.md]
    snakemake -j2 grace_period
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import h5py

from ..errors import ConfigError
from ..io import run_output_header

__all__ = ["stop_once", "rewrite_seconds", "main"]


def rewrite_seconds(src: Path, dst: Path) -> float:
    """Seconds to write every object of the HDF5 file ``src`` into ``dst`` and fsync it."""
    t0 = time.perf_counter()
    with h5py.File(src, "r") as fi, h5py.File(dst, "w") as fo:
        for k, v in fi.attrs.items():
            fo.attrs[k] = v
        for name in fi:
            fi.copy(fi[name], fo, name)
        fo.flush()
    fd = os.open(dst, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    return time.perf_counter() - t0


def stop_once(cmd: list[str], work: Path, after_s: float, timeout_s: float = 600.0) -> dict:
    """Run ``cmd``, SIGTERM it after ``after_s`` s, and measure its stop (see the module)."""
    log_path = work / "case.log"
    with open(log_path, "w") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                env={**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"})
        try:
            proc.wait(timeout=after_s)
            return {"after_s": after_s, "status": proc.returncode, "stop_s": float("nan"),
                    "note": "ended before the signal", "checkpoint_mb": float("nan"), "rewrite_s": float("nan")}
        except subprocess.TimeoutExpired:
            pass
        t0 = time.perf_counter()
        proc.send_signal(signal.SIGTERM)
        try:
            status = proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            status = proc.wait()
        stop_s = time.perf_counter() - t0
    cps = sorted((work / "work").glob("checkpoint_*.h5"), key=lambda p: p.stat().st_mtime)
    row = {"after_s": after_s, "status": status, "stop_s": stop_s, "note": "", "checkpoint_mb": float("nan"),
           "rewrite_s": float("nan")}
    if cps:
        row["checkpoint_mb"] = cps[-1].stat().st_size / 1e6
        row["rewrite_s"] = rewrite_seconds(cps[-1], work / "rewrite.h5")
        with h5py.File(cps[-1], "r") as f:
            row["t_sim"] = float(f["state/engine"].attrs.get("time", float("nan")))
    else:
        row["note"] = "no checkpoint written"
    return row


def bed_facts(bed: Path) -> tuple[int, float]:
    """``(disks, particle_scale)`` of a bed artefact, as it records them (its config)."""
    import json
    with h5py.File(bed, "r") as f:
        n = int(f["particles/id"].shape[0])
        cfg = json.loads(f.attrs.get("config_json", "{}"))
    return n, float(cfg.get("particles", {}).get("particle_scale", float("nan")))


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m leakdem.studies.grace_period",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", type=Path, default=Path("results/default/config.yaml"))
    ap.add_argument("--bed", type=Path, default=Path("results/default/bed.h5"))
    ap.add_argument("--calibration", type=Path, default=None,
                    help="the calibration artefact, where the profile's contact source is calibrated")
    ap.add_argument("--case", default="1", help="a case with water (default: 1)")
    ap.add_argument("--after", type=float, nargs="+", default=[45.0, 90.0],
                    help="wall seconds after the start at which SIGTERM is sent, one repeat each")
    ap.add_argument("--scale", type=float, default=None,
                    help="the bed's particle scale, for the estimate at scale 1 (default: what the bed artefact records)")
    ap.add_argument("--out", type=Path, default=Path("results/default/grace_period.md"))
    return ap


def main(argv=None) -> int:
    ap = parser()
    a = ap.parse_args(argv)
    try:
        _check(a)
    except ConfigError as e:
        ap.error(str(e))
    return _run(a)


def _check(a) -> None:
    for key in ("config", "bed", "calibration"):
        if getattr(a, key) is not None and not getattr(a, key).is_file():
            raise ConfigError(f"--{key}", str(getattr(a, key)), "an existing file")
    if any(t <= 0 for t in a.after):
        raise ConfigError("--after", a.after, "seconds > 0")


def _run(a) -> int:
    n, bed_scale = bed_facts(a.bed)
    scale = a.scale or bed_scale
    rows = []
    for after in a.after:
        with tempfile.TemporaryDirectory(prefix="grace_") as tmp:
            work = Path(tmp)
            cmd = ["leakdem", "case", "--config", str(a.config), "--bed", str(a.bed), "--case", a.case,
                   "--threads", "1", "--work-dir", str(work / "work"), "--out", str(work / "case.h5")]
            if a.calibration is not None:
                cmd[4:4] = ["--calibration", str(a.calibration)]
            row = stop_once(cmd, work, after)
            rows.append(row)
            print(row, flush=True)
    ratio = scale ** 2
    command = (f"python -m leakdem.studies.grace_period --config {a.config} --bed {a.bed}"
               + (f" --calibration {a.calibration}" if a.calibration else "") + f" --case {a.case} --after {' '.join(f'{t:g}' for t in a.after)} --out {a.out}")
    L = ["# SIGTERM to exit: the stop a grace period must cover", "", *run_output_header(command),
         f"Case {a.case} of the profile ({n:,} disks, particle_scale {scale:g}), one engine thread, on {a.bed}; "
         "SIGTERM after the wall seconds given, from scratch each time. The checkpoint write: its datasets "
         "written again with h5py and fsync'd.", "",
         "| SIGTERM after (wall s) | simulated t at the stop (s) | SIGTERM to exit (s) | exit status | "
         "checkpoint (MB) | checkpoint write (s) |", "|---|---|---|---|---|---|"]
    for r in rows:
        L.append(f"| {r['after_s']:g} | {r.get('t_sim', float('nan')):.3f} | {r['stop_s']:.2f} | {r['status']} | "
                 f"{r['checkpoint_mb']:.1f} | {r['rewrite_s']:.2f} |" + (f" {r['note']}" if r["note"] else ""))
    ok = [r for r in rows if r["checkpoint_mb"] == r["checkpoint_mb"]]
    if ok:
        mb = max(r["checkpoint_mb"] for r in ok)
        w = max(r["rewrite_s"] for r in ok)
        s = max(r["stop_s"] for r in ok)
        L += ["", f"- Longest stop measured: {s:.2f} s; largest checkpoint {mb:.1f} MB, written in {w:.2f} s.",
              f"- Estimated at the paper's disks (particle_scale 1, about {n * ratio:,.0f} disks: x{ratio:.1f} the "
              f"disks), not measured: the checkpoint x{ratio:.1f} (~{mb * ratio:.0f} MB, its write ~{w * ratio:.2g} s) "
              f"and the stop x{ratio:.1f} (~{s * ratio:.2g} s: the steps to the next safe one and a seepage solve "
              "grow with the disks)."]
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text("\n".join(L) + "\n")
    print("\n".join(L))
    bad = [r for r in rows if r["status"] != 143]
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
