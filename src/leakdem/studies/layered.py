"""Compare the cases of a layered profile with those of its uniform counterpart.

For each profile folder and case artefact: eroded mass (kg per m run) and, for a layered
bed, its share by ground layer (from the removed grains' ids and the bed's layer of each
id); maximum surface settlement, pit width and depth at the end (m); water inflow at the
end (m^2/s); and the bed's configured vs measured layer interfaces (m). ``--at T`` adds
the eroded mass, settlement and pit width at the sample nearest T seconds (e.g. the
report's evaluation horizon).

    python benchmarks/compare_layered.py results/two_layer results/two_layer_uniform --at 2.1
"""
import glob
import json
import sys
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


args = sys.argv[1:]
at = None
if "--at" in args:
    i = args.index("--at")
    at = float(args[i + 1])
    del args[i:i + 2]
for folder in args:
    bed, layer_of = bed_summary(folder)
    print(folder, json.dumps(bed))
    for path in sorted(glob.glob(f"{folder}/cases/*.h5")):
        print("  ", Path(path).name, json.dumps(case_summary(path, layer_of, at)))
