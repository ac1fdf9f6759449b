"""What a leakage case records: time series (one table with units), surface profiles,
contact fabric, stress maps and snapshots; the recorder's layout is shared by the
checkpoint and the artefact, so a resumed run records what an uninterrupted one does."""
from __future__ import annotations

import numpy as np

from .. import defects
from .. import measure as ms
from ..config import RunConfig
from ..dem import Simulation
from ..io import write_dataset

# Every time series a case records, in the order of the artefact: (unit, meaning). The
# one table of their names and units: the recorder fills exactly these, the writer takes
# each unit from here, and a name not in it is refused (no unit is guessed).
SERIES = {
    "t": ("s", "simulated time of the sample"),
    "step": ("1", "DEM step of the sample"),
    "paper_step": ("1", "the paper's PFC steps equivalent to t"),
    "removed_count": ("1", "particles eroded into the pipe so far"),
    "removed_mass": ("kg/m", "mass eroded into the pipe so far"),
    "max_settlement": ("m", "largest surface settlement"),
    "max_settlement_x": ("m", "where the largest settlement is"),
    "pit_width": ("m", "pit width at the settlement threshold"),
    "pit_depth": ("m", "pit depth"),
    "peak_disp": ("m", "peak vertical particle displacement"),
    "peak_szz": ("Pa", "peak vertical stress of the domain (walls and pipe excluded)"),
    "peak_szz_x": ("m", "where the peak vertical stress is, horizontal"),
    "peak_szz_z": ("m", "where the peak vertical stress is, vertical"),
    "shoulder_left_szz": ("Pa", "peak vertical stress over the left pipe shoulder"),
    "shoulder_left_x": ("m", "where it is, horizontal"),
    "shoulder_left_z": ("m", "where it is, vertical"),
    "shoulder_right_szz": ("Pa", "peak vertical stress over the right pipe shoulder"),
    "shoulder_right_x": ("m", "where it is, horizontal"),
    "shoulder_right_z": ("m", "where it is, vertical"),
    "kinetic_energy": ("J/m", "kinetic energy of the particles"),
    "coordination": ("1", "mean coordination number"),
    "R_H": ("1", "contact retention in the horizontal sectors"),
    "R_V": ("1", "contact retention in the vertical sectors"),
    "delta_HV": ("1", "R_V - R_H"),
    "inflow": ("m^2/s", "water inflow through the top (0 without seepage)"),
    "outflow": ("m^2/s", "water outflow through the defect (0 without seepage)"),
    "re_mean": ("1", "Ergun's particle Reynolds number rho_w |q| d_p / (mu (1 - n)), area mean over the fluid cells "
                     "(NaN without seepage; Darcy holds to about 1-10)"),
    "re_opening": ("1", "the same Reynolds number of the flow through the opening (NaN without seepage)"),
    "orifice_ratio": ("1", "inflow over the opening's free-orifice bound W sqrt(2 g (gwl - z_defect)) (NaN without "
                           "seepage; above 1 no porous-flow law describes the water)"),
    "top_head": ("m", "mean head on the top of the fluid domain (gwl with a fixed head; NaN without seepage)"),
}

# The datasets of a snapshot and their units (same rule: no unit is guessed).
SNAPSHOT_UNITS = {
    "x": "m", "z": "m", "r": "m", "ux": "m", "uz": "m", "vx": "m/s", "vz": "m/s", "layer": "1",
    "ci_x": "m", "ci_z": "m", "cj_x": "m", "cj_z": "m", "fn": "N/m", "sx": "m", "sz": "m", "szz": "Pa",
    "particle_sxx": "Pa", "particle_szz": "Pa", "particle_sxz": "Pa",
    "vertices": "m", "triangles": "1", "head": "m", "gradient": "1", "porosity_cells": "1",
}


def series_unit(name: str) -> str:
    """The unit of time series ``name``; a name not in ``SERIES`` is refused."""
    try:
        return SERIES[name][0]
    except KeyError:
        raise KeyError(f"no time series {name!r}: the recorded series are {list(SERIES)}") from None


def snapshot_unit(name: str) -> str:
    """The unit of snapshot dataset ``name``; a name not in ``SNAPSHOT_UNITS`` is refused."""
    try:
        return SNAPSHOT_UNITS[name]
    except KeyError:
        raise KeyError(f"no snapshot dataset {name!r}: they are {list(SNAPSHOT_UNITS)}") from None


class Recorder:
    """Time series, surface profiles, fabric histograms and snapshots of a case."""

    def __init__(self, run: RunConfig, sim: Simulation, coupling, paper_dt, snapshot_steps, case=None):
        self.run = run
        self.g = run.scene.geometry
        # The shoulders are sought either side of the vertical through the (main) defect's
        # mouth, above it (leakdem.defects.defect_axis; the crown for the paper's cases).
        angle = case.defect_angle if case is not None else 0.0
        self.axis_x, self.axis_z = defects.defect_axis(self.g.pipe_x, self.g.pipe_z, self.g.pipe_radius, angle)
        self.lk = run.leakage
        self.d = run.scene.particles.mean_diameter
        self.paper_dt = paper_dt
        self.coupling = coupling
        self.snapshot_steps = list(snapshot_steps)
        self.series = {k: [] for k in SERIES}
        self.surface_s = []
        self.fabric_counts = []
        # The vertical-stress map of every sample (small: cells of leakage.stress_cell), so
        # any claim can be read at any evaluation horizon, not only at the snapshots.
        self.stress_szz = []
        self.stress_x = self.stress_z = None
        # The same on fine cells (leakage.stress_fine_cell): cell-sum maps from which
        # measurement circles of any radius, centred anywhere on the fine grid, are read
        # after the run (leakdem.measure.stress.circle_average).
        self.stress_fine = []
        self.stress_fine_x = self.stress_fine_z = None
        self.snapshots = []
        self.x_range = (0.0, self.g.width)
        self.bin_width = self.lk.surface_bin_diameters * self.d
        p = sim.p
        a = p.alive
        self.surface_x, self.h0 = ms.surface_profile(p.x, p.z, p.r, x_range=self.x_range,
                                                     bin_width=self.bin_width, alive=a)
        # The pipe is solid ground too: where the sand above it is gone, the surface is
        # its crown, not the highest grain left beside it.
        dx = self.surface_x - self.g.pipe_x
        rp = self.g.pipe_radius
        self.floor = np.where(np.abs(dx) < rp, self.g.pipe_z + np.sqrt(np.maximum(rp * rp - dx * dx, 0.0)),
                              -np.inf)
        c = sim.contacts()
        self.fabric_edges = None
        self.counts0 = self._fabric(c)[0]
        # The paper counts contacts over its soil domain (Sec. 3.3.1) and draws force chains
        # in the window of its Figure 11 (x 1.5-6.5 m, z 0.5-3.5 m of the 8 x 4 m box with
        # a 1 m pipe at (4, 1): here 2.5 pipe diameters either side of the pipe, from its
        # invert up 3 diameters, clipped to the box, so it moves with the pipe): both are
        # recorded beside leakage.fabric_region.
        self.fabric_windows = {"domain": (0.0, self.g.width, 0.0, self.g.height),
                               "figure11": defects.figure11_window(self.g.width, self.g.height, self.g.pipe_x,
                                                                   self.g.pipe_z, self.g.pipe_diameter)}
        self.window_counts0 = {k: self._fabric(c, w)[0] for k, w in self.fabric_windows.items()}
        self.window_counts = {k: [] for k in self.fabric_windows}
        self.mass0 = float(p.m[a].sum())

    def _fabric(self, c, region=None):
        counts, edges = ms.angle_histogram(c.nx, c.nz, bin_width=5.0, cx=c.cx, cz=c.cz,
                                           region=tuple(self.lk.fabric_region if region is None else region))
        self.fabric_edges = edges
        return counts, edges

    def _stress(self, c):
        return ms.stress_grid(c.cx, c.cz, c.fx, c.fz, c.lx, c.lz,
                              (0.0, self.g.width, 0.0, self.g.height), self.lk.stress_cell)

    def __call__(self, sim: Simulation):
        g = self.g
        p = sim.p
        a = p.alive
        c = sim.contacts()
        log_ = sim.removed
        t = sim.time
        s = self.series
        s["t"].append(t)
        s["step"].append(sim.step)
        s["paper_step"].append(t / self.paper_dt)
        eroded = np.asarray(log_["kind"]) == 1
        s["removed_count"].append(int(eroded.sum()))
        s["removed_mass"].append(float(np.asarray(log_["mass"])[eroded].sum()) if eroded.any() else 0.0)
        _, h = ms.surface_profile(p.x, p.z, p.r, x_range=self.x_range, bin_width=self.bin_width, alive=a)
        settle = self.h0 - np.fmax(h, self.floor)
        self.surface_s.append(settle)
        finite = np.isfinite(settle)
        if finite.any():
            k = int(np.nanargmax(np.where(finite, settle, -np.inf)))
            s["max_settlement"].append(float(settle[k]))
            s["max_settlement_x"].append(float(self.surface_x[k]))
            pit = ms.pit_metrics(self.surface_x, np.nan_to_num(settle, nan=0.0),
                                 threshold=self.lk.settlement_threshold_diameters * self.d)
            s["pit_width"].append(float(pit.width) if np.isfinite(pit.width) else 0.0)
            s["pit_depth"].append(float(max(pit.depth, 0.0)) if np.isfinite(pit.depth) else 0.0)
        else:
            for key in ("max_settlement", "max_settlement_x", "pit_width", "pit_depth"):
                s[key].append(np.nan)
        pk = ms.peak_vertical_displacement(p.z, p.z0, alive=a)
        s["peak_disp"].append(float(pk.value))
        field = self._stress(c)
        self.stress_x, self.stress_z = field.x, field.z
        self.stress_szz.append(np.asarray(field.szz, float))
        fine = ms.stress_grid(c.cx, c.cz, c.fx, c.fz, c.lx, c.lz, (0.0, g.width, 0.0, g.height),
                              self.lk.stress_fine_cell)
        self.stress_fine_x, self.stress_fine_z = fine.x, fine.z
        self.stress_fine.append(np.asarray(fine.szz, np.float32))
        exclude = ms.wall_cell_mask(field, box=(0.0, g.width, 0.0),
                                    circles=[(g.pipe_x, g.pipe_z, g.pipe_radius)])
        peak = ms.peak_stress(field.x, field.z, field.szz, exclude=exclude)
        s["peak_szz"].append(float(peak.value))
        s["peak_szz_x"].append(float(peak.x))
        s["peak_szz_z"].append(float(peak.z))
        sh = ms.shoulder_peaks(field.x, field.z, field.szz, x_axis=self.axis_x,
                               z_band=(self.axis_z, g.height - 2 * self.lk.stress_cell),
                               min_offset=0.5 * g.pipe_radius, exclude=exclude)
        for side, pk_ in (("left", sh.left), ("right", sh.right)):
            s[f"shoulder_{side}_szz"].append(float(pk_.value))
            s[f"shoulder_{side}_x"].append(float(pk_.x))
            s[f"shoulder_{side}_z"].append(float(pk_.z))
        s["kinetic_energy"].append(sim.kinetic_energy())
        s["coordination"].append(float(ms.coordination_number(c.i, c.j, len(p), alive=a, wall_p=c.wall_p)))
        counts, edges = self._fabric(c)
        self.fabric_counts.append(counts)
        for k, w in self.fabric_windows.items():
            self.window_counts[k].append(self._fabric(c, w)[0])
        R = ms.retention(counts, self.counts0)
        rh, rv, dhv = ms.sector_means(R, edges)
        s["R_H"].append(float(rh))
        s["R_V"].append(float(rv))
        s["delta_HV"].append(float(dhv))
        if self.coupling is not None and self.coupling.active and self.coupling.head is not None:
            fl = self.coupling.boundary_fluxes()
            s["inflow"].append(float(fl["inflow_top"]))
            s["outflow"].append(float(fl["outflow_defect"]))
            regime = self.coupling.flow_regime()
        else:
            s["inflow"].append(0.0)
            s["outflow"].append(0.0)
            regime = dict.fromkeys(("re_mean", "re_opening", "orifice_ratio", "top_head"), np.nan)
        for key, value in regime.items():
            s[key].append(float(value))
        if sim.step in self.snapshot_steps:
            self.snapshots.append(self._snapshot(sim, c, field))

    def _snapshot(self, sim, c, field):
        p = sim.p
        a = p.alive
        k = len(self.snapshots)
        n = len(self.snapshot_steps)
        labels = {0: "onset", n - 1: "end"}
        label = labels.get(k, f"{k}/{n - 1}")
        snap = {"attrs": {"t": sim.time, "step": sim.step, "paper_step": sim.time / self.paper_dt,
                          "label": label},
                "x": p.x[a], "z": p.z[a], "r": p.r[a], "ux": p.x[a] - p.x0[a], "uz": p.z[a] - p.z0[a],
                "vx": p.vx[a], "vz": p.vz[a], "layer": p.layer[a],
                "ci_x": p.x[c.i], "ci_z": p.z[c.i], "cj_x": p.x[c.j], "cj_z": p.z[c.j], "fn": c.fn,
                "sx": field.x, "sz": field.z, "szz": field.szz}
        # Per-particle Love-Weber stress (wall contacts included), for particle colouring.
        psxx, pszz, psxz = ms.particle_stress(
            p.x, p.z, p.r, c.i, c.j, c.cx, c.cz, c.fx, c.fz,
            wall=(c.wall_p, c.wall_cx, c.wall_cz, c.wall_fx, c.wall_fz))
        snap["particle_sxx"], snap["particle_szz"], snap["particle_sxz"] = psxx[a], pszz[a], psxz[a]
        cp = self.coupling
        if cp is not None and cp.active and cp.head is not None:
            snap["vertices"] = cp.vertices
            snap["triangles"] = cp.triangles
            snap["head"] = cp.head
            snap["gradient"] = cp.hydraulic_gradient  # i = -grad h (the seepage direction)
            snap["porosity_cells"] = cp.porosity
        return snap

    # ---- persistence (checkpoint and artefact share the layout)
    def write(self, f):
        for k in self.series:  # a series not in the table has no unit: refused, never guessed
            series_unit(k)
        ser = f.create_group("series")
        for k in SERIES:
            write_dataset(ser, k, np.asarray(self.series[k], float), series_unit(k), SERIES[k][1])
        srf = f.create_group("surface")
        write_dataset(srf, "x", self.surface_x, "m", "bin centres")
        write_dataset(srf, "h0", self.h0, "m", "initial surface height")
        write_dataset(srf, "s", np.asarray(self.surface_s).reshape(len(self.surface_s), -1), "m",
                      "settlement (positive down), one row per sample")
        write_dataset(srf, "t", np.asarray(self.series["t"]), "s")
        fab = f.create_group("fabric")
        write_dataset(fab, "edges", self.fabric_edges, "deg", "5-degree bins of contact-normal angle")
        write_dataset(fab, "counts0", self.counts0, "1", "contacts at the start of leakage")
        write_dataset(fab, "counts", np.asarray(self.fabric_counts).reshape(len(self.fabric_counts), -1),
                      "1", "contacts per bin, one row per sample")
        write_dataset(fab, "t", np.asarray(self.series["t"]), "s")
        fab.attrs["region"] = tuple(self.lk.fabric_region)
        for k, w in self.fabric_windows.items():
            write_dataset(fab, f"counts0_{k}", self.window_counts0[k], "1",
                          f"contacts at the start of leakage in x {w[0]:.3g}-{w[1]:.3g} m, z {w[2]:.3g}-{w[3]:.3g} m")
            write_dataset(fab, f"counts_{k}", np.asarray(self.window_counts[k]).reshape(len(self.window_counts[k]), -1),
                          "1", "contacts per bin, one row per sample")
            fab.attrs[f"region_{k}"] = tuple(w)
        if self.stress_szz:
            sts = f.create_group("stress")
            write_dataset(sts, "x", self.stress_x, "m", "cell centres")
            write_dataset(sts, "z", self.stress_z, "m", "cell centres")
            write_dataset(sts, "szz", np.asarray(self.stress_szz), "Pa",
                          "Love-Weber vertical stress (compression positive), one map [z, x] per sample")
            write_dataset(sts, "t", np.asarray(self.series["t"]), "s")
        if self.stress_fine:
            fin = f.create_group("stress_fine")
            write_dataset(fin, "x", self.stress_fine_x, "m", "cell centres")
            write_dataset(fin, "z", self.stress_fine_z, "m", "cell centres")
            write_dataset(fin, "szz", np.asarray(self.stress_fine, np.float32), "Pa",
                          "Love-Weber vertical stress on the fine cells (leakage.stress_fine_cell), "
                          "one map [z, x] per sample")
            write_dataset(fin, "t", np.asarray(self.series["t"]), "s")
        sn = f.create_group("snapshots")
        for k, snap in enumerate(self.snapshots):
            g = sn.create_group(f"{k:02d}")
            for key, v in snap["attrs"].items():
                g.attrs[key] = v
            for key, v in snap.items():
                if key != "attrs":
                    write_dataset(g, key, v, snapshot_unit(key))

    def restore(self, f):
        self.series = {k: f["series"][k][()].tolist() for k in SERIES}
        self.series["step"] = [int(v) for v in self.series["step"]]
        self.surface_s = list(f["surface/s"][()])
        self.fabric_counts = list(f["fabric/counts"][()])
        for k in self.fabric_windows:
            if f"fabric/counts_{k}" in f:
                self.window_counts0[k] = f[f"fabric/counts0_{k}"][()]
                self.window_counts[k] = list(f[f"fabric/counts_{k}"][()])
        if "stress" in f:
            self.stress_x, self.stress_z = f["stress/x"][()], f["stress/z"][()]
            self.stress_szz = list(f["stress/szz"][()])
        if "stress_fine" in f:
            self.stress_fine_x, self.stress_fine_z = f["stress_fine/x"][()], f["stress_fine/z"][()]
            self.stress_fine = list(f["stress_fine/szz"][()])
        self.snapshots = []
        for k in sorted(f["snapshots"]):
            g = f["snapshots"][k]
            snap = {"attrs": {a: (v.item() if hasattr(v, "item") else v) for a, v in g.attrs.items()}}
            for key in g:
                snap[key] = g[key][()]
            self.snapshots.append(snap)


__all__ = ["Recorder", "SERIES", "SNAPSHOT_UNITS", "series_unit", "snapshot_unit"]
