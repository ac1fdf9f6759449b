"""Compare the cases of a layered profile with those of its uniform counterpart.

For each profile folder and case artefact: eroded mass (kg per m run) and, for a layered
bed, its share by ground layer (from the removed grains' ids and the bed's layer of each
id); maximum surface settlement, pit width and depth at the end (m); water inflow at the
end (m^2/s); and the bed's configured vs measured layer interfaces (m). ``--at T`` adds
the eroded mass, settlement and pit width at the sample nearest T seconds (e.g. the
report's evaluation horizon).

    python -m leakdem.studies.layered results/two_layer results/two_layer_uniform --at 2.1
    python -m leakdem.studies.layered results/two_layer results/two_layer_uniform --at 2.1 --out results/layered.md

Reads each folder's ``bed.h5`` and ``cases/*.h5``. Prints one JSON line per bed and per
case; ``--out`` also writes the same numbers as Markdown tables (a bed table and a case
table, opening with the run output's date, revision, machine and command).
"""
from __future__ import annotations

import argparse
import glob
import json
import math
from pathlib import Path

import h5py
import numpy as np


def bed_summary(folder):
    with h5py.File(Path(folder) / "bed.h5") as f:
        rep = dict(f["report"].attrs)
        ids, layer = f["particles/id"][()], f["particles/layer"][()]
        layered = "layers_json" in f.attrs
        names = [L["name"] for L in json.loads(f.attrs["layers_json"])] if layered else None
    out = {"n_particles": int(ids.size), "porosity": float(rep["porosity"])}
    if layered:
        out["interfaces_config"] = [float(v) for v in rep["layer_interfaces_config"]]
        out["interfaces_measured"] = [round(float(v), 4) for v in rep["layer_interfaces_measured"]]
        out["particles_per_layer"] = dict(zip(names, np.bincount(layer).tolist()))
    return out, (dict(zip(ids.tolist(), layer.tolist())), names) if layered else None


def case_summary(path, layer_of, at=None):
    with h5py.File(path) as f:
        a = f.attrs
        ser = f["series"]
        out = {"case": str(a["case"]), "gwl": float(a["gwl"]), "duration_s": round(float(a["duration"]), 3),
               "eroded_mass": round(float(a["removed_mass"]), 2), "eroded_count": int(a["removed_count"]),
               "max_settlement": round(float(ser["max_settlement"][-1]), 4),
               "pit_width": round(float(ser["pit_width"][-1]), 3),
               "pit_depth": round(float(ser["pit_depth"][-1]), 4),
               "inflow_end": float(ser["inflow"][-1]), "outflow_end": float(ser["outflow"][-1]),
               "wall_s": round(float(a["wall_seconds"]), 1)}
        if at is not None:
            k = int(np.argmin(np.abs(ser["t"][()] - at)))
            out[f"at_{ser['t'][k]:.2f}s"] = {
                "eroded_mass": round(float(ser["removed_mass"][k]), 2),
                "max_settlement": round(float(ser["max_settlement"][k]), 4),
                "pit_width": round(float(ser["pit_width"][k]), 3)}
        if layer_of is not None:
            lid, names = layer_of
            rem = f["removed"]
            kind, ids, mass = rem["kind"][()], rem["id"][()], rem["mass"][()]
            er = kind == 1
            per = np.zeros(len(names))
            for i, m in zip(ids[er], mass[er]):
                per[lid[int(i)]] += m
            out["eroded_mass_by_layer"] = dict(zip(names, np.round(per, 2).tolist()))
    return out


def case_paths(folder) -> list[str]:
    return sorted(glob.glob(f"{folder}/cases/*.h5"))


def _revision(path) -> str:
    with h5py.File(path, "r") as f:
        return str(f.attrs.get("git_revision", ""))


def _num(v, fmt) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def _pairs(d: dict | None, fmt="g") -> str:
    return "-" if not d else ", ".join(f"{k} {format(v, fmt)}" for k, v in d.items())


def markdown(summaries, command: str, revisions=()) -> list[str]:
    """The bed and case tables of ``[(folder, bed summary, [(artefact name, case summary)])]``,
    opening with the run output's header."""
    from ..io import run_output_header
    L = ["# Layered and uniform profiles, case by case", "", *run_output_header(command, revisions),
         "| folder | particles | porosity | interfaces configured (m) | measured (m) | particles per layer |",
         "|---|---|---|---|---|---|"]
    for folder, bed, _ in summaries:
        cfg_if, meas_if = bed.get("interfaces_config"), bed.get("interfaces_measured")
        L.append(f"| {folder} | {bed['n_particles']} | {bed['porosity']:.4f} | "
                 f"{'-' if cfg_if is None else ', '.join(format(v, 'g') for v in cfg_if)} | "
                 f"{'-' if meas_if is None else ', '.join(format(v, 'g') for v in meas_if)} | "
                 f"{_pairs(bed.get('particles_per_layer'), 'd')} |")
    at = any(k.startswith("at_") for _, _, cases in summaries for _, c in cases for k in c)
    head = ("| folder | artefact | case | gwl (m) | duration (s) | eroded (kg/m) | eroded grains | eroded by layer (kg/m) "
            "| max settlement (m) | pit width (m) | pit depth (m) | inflow at end (m^2/s) | outflow at end (m^2/s) "
            "| wall (s) |")
    n = head.count("|") - 1
    if at:
        head += " read at (s) | eroded there (kg/m) | settlement there (m) | pit width there (m) |"
        n += 4
    L += ["", head, "|" + "---|" * n]
    for folder, _, cases in summaries:
        for name, c in cases:
            row = (f"| {folder} | {name} | {c['case']} | {c['gwl']:g} | {c['duration_s']:g} | {c['eroded_mass']:g} | "
                   f"{c['eroded_count']} | {_pairs(c.get('eroded_mass_by_layer'))} | {c['max_settlement']:g} | "
                   f"{c['pit_width']:g} | {c['pit_depth']:g} | {c['inflow_end']:.4g} | {c['outflow_end']:.4g} | "
                   f"{c['wall_s']:g} |")
            if at:
                key = next((k for k in c if k.startswith("at_")), None)
                v = c.get(key) or {}
                t = float(key[3:-1]) if key else None
                row += (f" {_num(t, '.2f')} | {_num(v.get('eroded_mass'), 'g')} | "
                        f"{_num(v.get('max_settlement'), 'g')} | {_num(v.get('pit_width'), 'g')} |")
            L.append(row)
    return L


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+", help="profile results folders (results/<profile>)")
    ap.add_argument("--at", type=float, help="also read the eroded mass, settlement and pit width at the "
                                             "sample nearest this time (s)")
    ap.add_argument("--out", type=Path, help="also write the tables as Markdown to this file")
    a = ap.parse_args(argv)
    summaries, revisions = [], []
    for folder in a.folders:
        bed, layer_of = bed_summary(folder)
        print(folder, json.dumps(bed))
        revisions.append(_revision(Path(folder) / "bed.h5"))
        cases = []
        for path in case_paths(folder):
            c = case_summary(path, layer_of, a.at)
            print("  ", Path(path).name, json.dumps(c))
            cases.append((Path(path).name, c))
            revisions.append(_revision(path))
        summaries.append((folder, bed, cases))
    if a.out is not None:
        command = ("python -m leakdem.studies.layered " + " ".join(map(str, a.folders))
                   + ("" if a.at is None else f" --at {a.at:g}") + f" --out {a.out}")
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text("\n".join(markdown(summaries, command, revisions)) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
