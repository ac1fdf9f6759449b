"""Synthetic artefacts in the layouts the workflow writes, for testing figures, claims
and the report without running simulations. Test use only: the workflow never reads
these.

The series are shaped like the physics (settlement starting after an erosion stage,
a stress surge then decline, contacts lost more in the horizontal sectors, a pit that
stops widening) and scaled so that the paper's comparisons (C5, C7, C10-C13 ...) come out
at the paper's numbers: every claim of the unedited study is reproduced, and each test
edits one thing to break one claim. A replicate (``jitter``) scales every measured
intensity by ``1 + jitter``, so the replicates' spread is ``2 * max |jitter|``.
"""
from __future__ import annotations

import json

import h5py
import numpy as np

GEOM = {"width": 1.6, "height": 0.8, "pipe_x": 0.8, "pipe_z": 0.25, "pipe_diameter": 0.2}
PAPER_DT = 5.0e-5


def _ds(g, name, data, units):
    d = g.create_dataset(name, data=np.asarray(data))
    d.attrs["units"] = units
    return d


def _config(geom=GEOM, scale=2.0, cases=None, paper_steps=None):
    out = {"profile": "test", "geometry": dict(geom), "particles": {"particle_scale": scale},
           "cases": cases or {}}
    if paper_steps is not None:
        out["leakage"] = {"paper_steps": paper_steps}
    return out


def _provenance(f, cfg, seed=1):
    f.attrs["config_json"] = json.dumps(cfg)
    f.attrs["seed"] = seed
    f.attrs["git_revision"] = "0" * 40
    f.attrs["leakdem_version"] = "0.1.0"
    f.attrs["versions"] = json.dumps({"python": "3.11", "numpy": np.__version__})


def _lattice(geom, r):
    """A hexagonal packing of disks of mean radius r filling the box, minus the pipe."""
    rng = np.random.default_rng(0)
    dx = 2.05 * r
    dz = dx * np.sqrt(3) / 2
    xs, zs = [], []
    for k, z in enumerate(np.arange(r, geom["height"] - 0.5 * r, dz)):
        off = 0.5 * dx if k % 2 else 0.0
        for x in np.arange(r + off, geom["width"] - r, dx):
            xs.append(x)
            zs.append(z)
    x, z = np.array(xs), np.array(zs)
    keep = np.hypot(x - geom["pipe_x"], z - geom["pipe_z"]) > 0.5 * geom["pipe_diameter"] + r
    x, z = x[keep], z[keep]
    rr = rng.uniform(0.8 * r, 1.0 * r, x.size)
    return x, z, rr


def _ground_layer(z, interfaces):
    """Ground layer of each height: the number of interfaces below it (0 = bottom)."""
    return np.searchsorted(np.asarray(interfaces, float), z).astype(np.int16)


def make_bed(path, geom=GEOM, scale=2.0, n_layers=8, interfaces=None, interface_shift=0.004):
    """``interfaces`` (m, bottom up): a layered bed (README, Layered ground): its
    ``layers_json``, ground layer per particle and the report's configured and measured
    interfaces (measured = configured + ``interface_shift``)."""
    r = 0.0075 * scale
    x, z, rr = _lattice(geom, r)
    with h5py.File(path, "w") as f:
        f.attrs["kind"] = "leakdem-bed"
        _provenance(f, _config(geom, scale))
        f.attrs["particle_scale"] = scale
        f.attrs["dt"] = PAPER_DT * scale
        g = f.create_group("particles")
        _ds(g, "x", x, "m")
        _ds(g, "z", z, "m")
        _ds(g, "r", rr, "m")
        _ds(g, "id", np.arange(x.size), "1")
        if interfaces:
            tops = list(interfaces) + [geom["height"]]
            layers = [{"name": f"layer{k}", "z_bottom": ([0.0] + tops)[k], "z_top": tops[k],
                       "r_min": 0.006 * scale * (1 + k), "r_max": 0.009 * scale * (1 + k),
                       "density": 1800.0 + 100 * k, "mean_diameter": 0.015 * scale * (1 + k)} for k in range(len(tops))]
            f.attrs["layers_json"] = json.dumps(layers)
            _ds(g, "layer", _ground_layer(z, interfaces), "1")
        else:
            _ds(g, "layer", np.clip((z / geom["height"] * n_layers).astype(int), 0, n_layers - 1), "1")
        sf = f.create_group("stress_field")
        sx = np.arange(0.05, geom["width"], 0.1)
        sz = np.arange(0.05, geom["height"], 0.1)
        szz = 1800 * 0.84 * 9.81 * (geom["height"] - sz)[:, None] * np.ones(sx.size)[None, :]
        szz = szz * (1 + 0.03 * np.random.default_rng(1).standard_normal(szz.shape))
        _ds(sf, "x", sx, "m")
        _ds(sf, "z", sz, "m")
        _ds(sf, "szz", szz, "Pa")
        rep = f.create_group("report")
        rep.attrs["porosity"] = 0.16
        rep.attrs["wall_seconds"] = 12.0
        rep.attrs["n_particles"] = x.size
        if interfaces:
            rep.attrs["layer_interfaces_config"] = list(interfaces)
            rep.attrs["layer_interfaces_measured"] = [v + interface_shift for v in interfaces]
    return path


def _shear_tests(sigmas, phi_deg, c, drop=0.1):
    """Synthetic test records with every field the shear scene records."""
    from leakdem.artefacts.shear import TEST_ATTRS
    tests = []
    for sig in sigmas:
        u = np.linspace(0.0, 0.01, 101)
        peak = c + sig * np.tan(np.radians(phi_deg))
        tau = peak * (1 - np.exp(-u / 0.001)) * (1 - drop * np.clip((u - 0.004) / 0.006, 0, 1))
        t = {key: 0.0 for key in TEST_ATTRS}
        t.update(sigma_n=sig, velocity=0.02, peak=float(tau.max()), u_peak=float(u[np.argmax(tau)]),
                 residual=float(tau[-20:].mean()), peak_friction_angle_deg=phi_deg, sigma_mean=sig,
                 sigma_max_dev=0.01, sigma_chunk_max_dev=0.005, inertial_number=1e-4, wall_seconds=3.0,
                 steps=1000, dt=1e-4, consolidation_steps=1000, porosity=0.16, n_particles=300,
                 friction=0.3, rolling_friction=0.3, rate_check=False,
                 u=u, tau=tau, sigma=np.full(u.size, sig), sigma_chunk=np.full(u.size, sig),
                 top_z=0.3 + 1e-3 * u)
        tests.append(t)
    return tests


def _shear_sample(n=300):
    """A stand-in for the compacted sample (what the writer reads of a Simulation)."""
    from types import SimpleNamespace
    rng = np.random.default_rng(3)
    p = SimpleNamespace(alive=np.ones(n, bool), ids=np.arange(n), x=rng.uniform(0, 0.36, n),
                        z=rng.uniform(0, 0.24, n), r=rng.uniform(0.006, 0.009, n))
    return SimpleNamespace(p=p), {"length": 0.36, "height": 0.24, "porosity": 0.16}


def make_shear_test(path, sigma_n, phi_deg=29.5, c=3.0e3):
    """One normal stress (kind leakdem-shear-test), written by the package's own writer."""
    from leakdem.artefacts.shear import write_shear_test
    from leakdem.config import SceneConfig, ShearConfig
    tests = _shear_tests([sigma_n], phi_deg, c, drop=0.15)
    write_shear_test(path, tests, SceneConfig(), ShearConfig(), _shear_sample(), raw_config=_config())
    return path


def make_shear(path, sigmas=(50e3, 100e3, 150e3, 200e3), phi_deg=29.5, c=3.0e3):
    """The fitted direct-shear artefact (kind leakdem-shear): synthetic curves, written
    by the package's own writer with the fit's own summary."""
    from leakdem.artefacts.shear import write_shear
    from leakdem.config import SceneConfig, ShearConfig
    from leakdem.scenes.mohr_coulomb import summarize
    tests = _shear_tests(sigmas, phi_deg, c)
    sample = _shear_sample()
    summary = summarize(tests, sample[1], ShearConfig())
    summary["cohesion_pa"] = c
    write_shear(path, tests, summary, SceneConfig(), ShearConfig(), raw_config=_config(), sample=sample)
    return path


def _intensity(W, gwl):
    """Relative final settlement, shaped after the paper: +32 % from 13 to 17 cm;
    GWL 4 vs 0: +54.2 %, vs 3: +16.8 %."""
    w = 1.0 + 0.32 * (W - 0.13) / 0.04
    if gwl <= 0:
        g = 1.0 / 1.542
    elif gwl < 3.5:
        g = 1.0 / 1.168
    else:
        g = 1.0
    return w * g


# Whole-domain contact losses 1 - R at the calibrated horizon (0.7 T), (vertical,
# horizontal) sector: R_H and R_V fall with W and Delta_HV = R_V - R_H peaks at 15 cm
# (C10); GWL 4 vs 0 m at 15 cm: R_V -6.4 %, R_H -11.0 %, Delta_HV +38.2 %, rising with
# the water level (C13).
LOSS_GWL4 = {0.13: (0.09, 0.19), 0.15: (0.1108, 0.2335), 0.17: (0.14, 0.25)}
LOSS_GWL_SHARE = {0.0: (0.05 / 0.1108, 0.1388 / 0.2335), 3.0: (0.08 / 0.1108, 0.185 / 0.2335), 4.0: (1.0, 1.0)}
FLANK_DEG = 30.0     # the cone's flanks, beside the fabricated calibration's 30.2 deg (C14)


def _losses(W, gwl):
    ws = sorted(LOSS_GWL4)
    lv = float(np.interp(W, ws, [LOSS_GWL4[w][0] for w in ws]))
    lh = float(np.interp(W, ws, [LOSS_GWL4[w][1] for w in ws]))
    key = 0.0 if gwl <= 0 else (3.0 if gwl < 3.5 else 4.0)
    fv, fh = LOSS_GWL_SHARE[key]
    return lv * fv, lh * fh


def make_case(path, name, W, gwl, geom=GEOM, scale=2.0, duration=1.5, gwl_max=None, seed=1, defects=None,
              interfaces=None, jitter=0.0, fine=True):
    """A case artefact (kind leakdem-case). W: opening at the paper's scale (m);
    gwl in paper terms (0, 3, 4) decides the intensity; ``gwl_max`` maps it to the box.
    ``jitter``: a replicate's relative departure of every intensity (settlement, eroded
    mass, displacement, stresses, contact losses, flank angle); ``fine``: write the fine
    stress map (``stress_fine``), as cases do since leakage.stress_fine_cell.
    ``defects``: ``[(model width m, angle deg), ...]`` as a case off the crown records them
    (the series stay the crown's shape); ``interfaces``: the snapshots' ``layer`` is the
    ground layer of ``make_bed(..., interfaces)``."""
    rng = np.random.default_rng(seed)
    H, L, xp = geom["height"], geom["width"], geom["pipe_x"]
    crown = geom["pipe_z"] + 0.5 * geom["pipe_diameter"]
    d = 0.015 * scale
    inten = _intensity(W, gwl) * (1 + jitter)
    water = gwl > 0
    gwl_model = 0.0 if not water else (H if gwl_max is None else H * gwl / gwl_max)
    nt = 61
    t = np.linspace(0.0, duration, nt)
    T = duration
    # The domain peak rises to its surge at 0.1 T, then falls linearly; the baseline (W 15
    # cm, GWL 4 m) has fallen by the paper's 13.2 % at 0.7 T: the calibrated horizon. The
    # GWL 3 and 0 m cases reach the paper's 60 kPa there. Settlement has one time course
    # for every case, scaled by the paper's ratios, so they hold at any time.
    t_h = 0.7 * T
    t_onset, t_slow = 0.05 * T, 0.10 * T
    t_collapse = 0.50 * T
    S_final = 0.4 * H * inten
    # The pit stops widening at 0.75 T (C14 reads the finished pit).
    tf = np.minimum(t, 0.75 * T)
    g_t = np.where(tf < t_slow, 0.0, np.where(tf < t_collapse, 0.3 * (tf - t_slow) / (t_collapse - t_slow),
                                              0.3 + 0.7 * (tf - t_collapse) / (T - t_collapse)))
    S = S_final * g_t
    peak_disp = 1.5 * S_final * (1 - np.exp(-np.clip(t - t_onset, 0, None) / ((0.5 - 1.5 * (W - 0.15)) * T)))
    # GWL 4 m surges to 79.5 kPa, so that its shoulders read the paper's 77 kPa at a third
    # of the horizon and 69 kPa at it (C5) while its peak falls the paper's 13.2 % (76 -> 66
    # kPa, the horizon's anchor); GWL 3 and 0 m: the paper's 67 -> 60 and 64 -> 60 kPa (C12).
    surge = 79.5e3 if gwl > 3.5 else (67e3 if water else 64e3)
    ts = 0.1 * T
    k_h = (t_h - ts) / (T - ts)
    if gwl > 3.5:
        final = surge * (1 - 0.1316 / k_h - 3.0 * (W - 0.15))
    else:
        final = surge - (surge - 60e3) / k_h
    base = 0.8 * surge
    peak_szz = (1 + jitter) * np.where(t < ts, base + (surge - base) * t / ts,
                                       surge + (final - surge) * (t - ts) / (T - ts))
    sh_z = np.where(t < ts, 0.72 * H, 0.72 * H - 0.4 * H * (t - ts) / (T - ts))
    shoulder = 0.97 * peak_szz
    n_bins = 72
    edges = np.arange(0.0, 360.0 + 1e-9, 5.0)
    centres = 0.5 * (edges[1:] + edges[:-1])
    counts0 = np.full(n_bins, 400)
    # Per bin R = 1 - (t / t_h) (l_V + (l_H - l_V) w), w = 1 on average over the horizontal
    # sectors and 0 over the vertical ones, so the sector means are l_H and l_V at t_h.
    lv, lh = (x * (1 + jitter) for x in _losses(W, gwl))
    hcos = np.abs(np.cos(np.radians(centres))) ** 4
    hm = (np.abs(((centres + 180) % 360) - 180) <= 15) | (np.abs(centres - 180) <= 15)
    vm = (np.abs(centres - 90) <= 15) | (np.abs(centres - 270) <= 15)
    wbin = (hcos - hcos[vm].mean()) / (hcos[hm].mean() - hcos[vm].mean())
    frac = np.clip(t / t_h, 0, None)[:, None]
    R_dom = 1 - frac * (lv + (lh - lv) * wbin[None, :])
    R = 1 - 2 * (1 - R_dom)            # the fabric region and Figure 11's window lose twice as much
    counts = np.round(counts0[None, :] * R).astype(int)
    hmask = (np.abs(((centres + 180) % 360) - 180) <= 15) | (np.abs(centres - 180) <= 15)
    vmask = (np.abs(centres - 90) <= 15) | (np.abs(centres - 270) <= 15)
    RH = (counts[:, hmask] / counts0[hmask]).mean(axis=1)
    RV = (counts[:, vmask] / counts0[vmask]).mean(axis=1)
    xb = np.arange(d, L, 2 * d)
    width_pit = 0.25 * L * (S / max(S_final, 1e-9)) ** 0.5
    angle = np.radians(FLANK_DEG * (1 + jitter))
    s_prof = np.zeros((nt, xb.size))
    for k in range(nt):
        if S[k] > 0:
            half = S[k] / np.tan(angle)
            s_prof[k] = np.clip(S[k] - np.abs(xb - xp) * S[k] / half, 0, None)
    h0 = np.full(xb.size, H)
    removed_mass = 1800 * np.pi * (0.0075 * scale) ** 2 * 40 * inten * np.clip(tf - t_onset, 0, None) / T
    n_removed = int(removed_mass[-1] / (1800 * np.pi * (0.0075 * scale) ** 2))

    x, z, r = _lattice(geom, 0.0075 * scale)
    with h5py.File(path, "w") as f:
        f.attrs["kind"] = "leakdem-case"
        f.attrs["case"] = name
        f.attrs["defect_width"] = W * scale
        f.attrs["defect_width_paper"] = W
        f.attrs["gwl"] = gwl_model
        f.attrs["particle_scale"] = scale
        f.attrs["dt"] = PAPER_DT * scale
        f.attrs["paper_dt"] = PAPER_DT
        f.attrs["steps"] = int(T / (PAPER_DT * scale))
        f.attrs["paper_steps"] = T / PAPER_DT
        f.attrs["duration"] = T
        f.attrs["wall_seconds"] = 30.0 + 10 * W
        if defects:
            f.attrs["defect_angle"] = float(defects[0][1])
            f.attrs["defects_json"] = json.dumps([[float(w), float(a)] for w, a in defects])
        _provenance(f, _config(geom, scale, {name: {"defect_width": W, "gwl": gwl_model}}, paper_steps=T / PAPER_DT),
                    seed)
        f.attrs["timings_json"] = json.dumps({"dem": 20.0, "seepage": 5.0})
        s = f.create_group("series")
        _ds(s, "t", t, "s")
        _ds(s, "step", np.round(t / (PAPER_DT * scale)).astype(int), "1")
        _ds(s, "paper_step", t / PAPER_DT, "1")
        _ds(s, "removed_count", np.round(removed_mass / removed_mass[-1] * n_removed).astype(int), "1")
        _ds(s, "removed_mass", removed_mass, "kg/m")
        _ds(s, "max_settlement", S, "m")
        _ds(s, "max_settlement_x", np.full(nt, xp), "m")
        _ds(s, "pit_width", 2 * width_pit, "m")
        _ds(s, "pit_depth", S, "m")
        _ds(s, "peak_disp", peak_disp, "m")
        _ds(s, "peak_szz", peak_szz, "Pa")
        _ds(s, "peak_szz_x", np.full(nt, xp - 0.2 * L), "m")
        _ds(s, "peak_szz_z", sh_z, "m")
        for side, sgn in (("left", -1), ("right", 1)):
            _ds(s, f"shoulder_{side}_szz", shoulder * (1 + 0.01 * sgn), "Pa")
            _ds(s, f"shoulder_{side}_x", np.full(nt, xp + sgn * 0.15 * L), "m")
            _ds(s, f"shoulder_{side}_z", sh_z, "m")
        _ds(s, "kinetic_energy", 1e-3 * np.exp(-t / T), "J/m")
        _ds(s, "coordination", 3.6 - 0.4 * np.clip(t / T, 0, 1), "1")
        _ds(s, "R_H", RH, "1")
        _ds(s, "R_V", RV, "1")
        _ds(s, "delta_HV", RV - RH, "1")
        q = 1e-4 * W * gwl if water else 0.0
        _ds(s, "inflow", np.full(nt, q), "m^2/s")
        _ds(s, "outflow", np.full(nt, q), "m^2/s")
        sg = f.create_group("surface")
        _ds(sg, "x", xb, "m")
        _ds(sg, "h0", h0, "m")
        _ds(sg, "s", s_prof, "m")
        _ds(sg, "t", t, "s")
        fb = f.create_group("fabric")
        _ds(fb, "edges", edges, "deg")
        _ds(fb, "counts0", counts0, "1")
        _ds(fb, "counts", counts, "1")
        _ds(fb, "t", t, "s")
        # The whole domain keeps most of its contacts (the far field rests); the Figure 11
        # window loses a share between the two.
        for win, Rw in (("domain", R_dom), ("figure11", R)):
            c0w = counts0 * 10
            cw = np.round(c0w[None, :] * Rw).astype(int)
            _ds(fb, f"counts0_{win}", c0w, "1")
            _ds(fb, f"counts_{win}", cw, "1")
        sx_ = np.linspace(0.05, L - 0.05, int(round(L / 0.1)))
        sz_ = np.linspace(0.05, H - 0.05, int(round(H / 0.1)))
        SX, SZ = np.meshgrid(sx_, sz_)
        over = 1800 * 0.84 * 9.81 * (H - SZ)
        maps = []
        for k in range(nt):
            on = float(t[k] > t_onset)
            dip = np.exp(-((SX - xp) ** 2) / (2 * (0.05 * L) ** 2)) * (SZ > crown) * on
            bump = sum(np.exp(-((SX - xp - sgn * 0.15 * L) ** 2) / (2 * (0.04 * L) ** 2)) *
                       np.exp(-((SZ - sh_z[k]) ** 2) / (2 * (0.08 * H) ** 2)) for sgn in (-1, 1))
            m = over * (1 - 0.8 * dip) + on * bump * np.maximum(shoulder[k] - over, 0)
            maps.append(m)
        st_ = f.create_group("stress")
        _ds(st_, "x", sx_, "m")
        _ds(st_, "z", sz_, "m")
        _ds(st_, "szz", np.array(maps), "Pa")
        _ds(st_, "t", t, "s")
        if fine:
            fx, fz, fmaps = _fine_maps(geom, t, peak_szz, t_onset, ts, t_h)
            fi = f.create_group("stress_fine")
            _ds(fi, "x", fx, "m")
            _ds(fi, "z", fz, "m")
            _ds(fi, "szz", fmaps, "Pa")
            _ds(fi, "t", t, "s")
        rm = f.create_group("removed")
        _ds(rm, "id", np.arange(n_removed), "1")
        _ds(rm, "t", np.sort(rng.uniform(t_onset, 0.75 * T, n_removed)), "s")
        _ds(rm, "mass", np.full(n_removed, 1800 * np.pi * (0.0075 * scale) ** 2), "kg/m")
        _ds(rm, "x", xp + rng.uniform(-0.5, 0.5, n_removed) * W * scale, "m")
        _ds(rm, "z", np.full(n_removed, crown), "m")
        _ds(rm, "kind", np.ones(n_removed, np.int64), "1")  # 1: through the opening, as the case writes
        labels = ["onset", "1/3", "2/3", "end"]
        snap_t = [t_onset, T / 3, 2 * T / 3, T]
        for k, (lab, ts_) in enumerate(zip(labels, snap_t)):
            g = f.create_group(f"snapshots/{k:02d}")
            g.attrs["t"] = ts_
            g.attrs["step"] = int(ts_ / (PAPER_DT * scale))
            g.attrs["paper_step"] = ts_ / PAPER_DT
            g.attrs["label"] = lab
            amp = np.interp(ts_, t, peak_disp)
            sig = 0.06 * L + 0.1 * L * ts_ / T
            uz = -amp * np.exp(-((x - xp) ** 2) / (2 * sig ** 2)) * (z > crown) * np.clip(
                1 - (z - crown) / (H - crown) * (1 - ts_ / T), 0, 1)
            keep = ~((np.abs(x - xp) < 0.5 * W * scale + 0.02 * L * k) & (z > crown) & (z < crown + 0.1 * k * H))
            _ds(g, "x", x[keep], "m")
            _ds(g, "z", (z + uz)[keep], "m")
            _ds(g, "r", r[keep], "m")
            _ds(g, "ux", np.zeros(keep.sum()), "m")
            _ds(g, "uz", uz[keep], "m")
            _ds(g, "vx", np.zeros(keep.sum()), "m/s")
            _ds(g, "vz", (uz / max(ts_, 1e-6))[keep], "m/s")
            _ds(g, "layer", (_ground_layer(z, interfaces) if interfaces else np.clip((z / H * 8).astype(int), 0, 7))[keep],
                "1")
            xs, zs = x[keep], (z + uz)[keep]
            order = np.argsort(xs)
            i = order[:-1]
            j = order[1:]
            near = np.hypot(xs[i] - xs[j], zs[i] - zs[j]) < 3 * 0.0075 * scale
            i, j = i[near], j[near]
            _ds(g, "ci_x", xs[i], "m")
            _ds(g, "ci_z", zs[i], "m")
            _ds(g, "cj_x", xs[j], "m")
            _ds(g, "cj_z", zs[j], "m")
            _ds(g, "fn", 1800 * 9.81 * (H - 0.5 * (zs[i] + zs[j])) * 0.03 * (1 + rng.uniform(0, 1, i.size)), "N/m")
            sx = np.arange(0.05, L, 0.1)
            sz = np.arange(0.05, H, 0.1)
            SX, SZ = np.meshgrid(sx, sz)
            over = 1800 * 0.84 * 9.81 * (H - SZ)
            dip = np.exp(-((SX - xp) ** 2) / (2 * (0.05 * L) ** 2)) * (SZ > crown) * (k > 0)
            bump = sum(np.exp(-((SX - xp - sgn * 0.15 * L) ** 2) / (2 * (0.04 * L) ** 2)) for sgn in (-1, 1)) * (k > 0)
            _ds(g, "sx", sx, "m")
            _ds(g, "sz", sz, "m")
            _ds(g, "szz", over * (1 - 0.8 * dip + 0.6 * bump), "Pa")
            if water:
                hg = g  # the fluid mesh lies in the snapshot, as the case runner writes it
                vx_, vz_ = np.meshgrid(np.linspace(0, L, 17), np.linspace(0, gwl_model, 9))
                verts = np.column_stack([vx_.ravel(), vz_.ravel()])
                nx_ = 17
                tris = []
                for a in range(8):
                    for b in range(16):
                        p0 = a * nx_ + b
                        tris += [[p0, p0 + 1, p0 + nx_ + 1], [p0, p0 + nx_ + 1, p0 + nx_]]
                tris = np.array(tris)
                cxy = verts[tris].mean(axis=1)
                dist = np.hypot(cxy[:, 0] - xp, cxy[:, 1] - crown) + 0.05
                head = gwl_model - 0.05 * gwl_model / dist * 0.1
                grad = np.column_stack([(cxy[:, 0] - xp), (cxy[:, 1] - crown)]) * (0.005 * gwl_model / dist ** 3)[:, None]
                _ds(hg, "vertices", verts, "m")
                _ds(hg, "triangles", tris, "1")
                _ds(hg, "head", head, "m")
                _ds(hg, "gradient", grad, "1")
        st = f.create_group("stages")
        st.attrs["t_onset"] = t_onset
        st.attrs["t_slow"] = t_slow
        st.attrs["t_collapse"] = t_collapse
        st.attrs["t_surge"] = ts
        st.attrs["t_settle"] = t_slow
        st.attrs["lead_time"] = t_slow - ts
        pit = f.create_group("pit")
        pit.attrs["angle_left"] = 29.0
        pit.attrs["angle_right"] = 29.4
        pit.attrs["angle_mean"] = 29.2
        pit.attrs["x_bottom"] = xp
        pit.attrs["z_bottom"] = H - S[-1]
        _ds(pit, "x", xb, "m")
        _ds(pit, "h", h0 - s_prof[-1], "m")
    return path


def shoulder_height(t, ts, t_h, crown, D):
    """Height (m) of the fabricated shoulders: 0.95 D above the crown until the surge, down
    to 0.25 D at the calibrated horizon (the paper's 1.5 and 2.0 D below the surface of its
    4 D deep box, here 0.75 and 0.25 D above a crown 2.25 D deep), never below 0.2 D."""
    k = np.clip((np.asarray(t, float) - ts) / (t_h - ts), 0, None)
    return crown + D * np.maximum(0.95 - 0.7 * k, 0.2)


def _fine_maps(geom, t, peak, t_onset, ts, t_h):
    """The fine stress map (cells of a tenth of the pipe diameter, as 0.1 m to the paper's
    1 m pipe): the overburden, a trough above the defect after the onset, and two flat-topped
    shoulders beside it whose circles read ``peak`` (right) and 0.99 ``peak`` (left) exactly."""
    L, H, xp, D = geom["width"], geom["height"], geom["pipe_x"], geom["pipe_diameter"]
    crown = geom["pipe_z"] + 0.5 * D
    cell = 0.1 * D
    x = np.linspace(0.5 * cell, L - 0.5 * cell, int(round(L / cell)))
    z = np.linspace(0.5 * cell, H - 0.5 * cell, int(round(H / cell)))
    X, Z = np.meshgrid(x, z)
    over = 1800 * 0.84 * 9.81 * (H - Z)
    half = 0.2 * D + 1.5 * cell          # plateau half-width: a circle of 0.2 D and a cell more
    zs = shoulder_height(t, ts, t_h, crown, D)
    out = np.empty((t.size, z.size, x.size), np.float32)
    for k in range(t.size):
        dip = np.exp(-((X - xp) ** 2) / (2 * (0.05 * L) ** 2)) * (Z > crown) * float(t[k] > t_onset)
        m = over * (1 - 0.8 * dip)
        for sgn, share in ((-1, 0.99), (1, 1.0)):
            xs = xp + sgn * 0.15 * L
            u = np.maximum(np.abs(X - xs) - half, 0)
            v = np.maximum(np.abs(Z - zs[k]) - half, 0)
            b = np.exp(-(u ** 2 + v ** 2) / (2 * (0.2 * D) ** 2))
            b *= 1 - 1e-4 * ((X - xs) ** 2 + (Z - zs[k]) ** 2) / half ** 2   # the circle at the centre is highest
            m = m + b * np.maximum(share * peak[k] - m, 0)
        out[k] = m
    return x, z, out


def make_calibration(path, trials=((0.3, 0.3, 2.0, 35.5), (0.243, 0.3, 2.0, 30.2)), converged=True,
                     target_deg=30.65, tol_deg=1.0, sigmas=(50e3, 100e3, 150e3, 200e3), c=3.0e3):
    """A calibration artefact (kind leakdem-calibration) written by the package's own
    writer; ``trials``: (friction, rolling_friction, stiffness_ratio, phi_deg) in order,
    the last is the chosen one."""
    from leakdem.artefacts.calibration import write_calibration
    from leakdem.config import CalibrationConfig, SceneConfig, ShearConfig
    recs = []
    for mu, mur, ratio, phi in trials:
        tests = [{"sigma_n": s, "peak": c + s * np.tan(np.radians(phi)), "residual": 0.8 * s * np.tan(np.radians(phi)),
                  "wall_seconds": 1.0} for s in sigmas]
        recs.append({"params": {"friction": mu, "rolling_friction": mur, "stiffness_ratio": ratio},
                     "phi_deg": phi, "c_pa": c, "r2": 0.999, "tests": tests})
    best = int(np.argmin([abs(t["phi_deg"] - target_deg) for t in recs]))
    res = {"trials": recs, "best": best, "converged": converged, "target_deg": target_deg, "tol_deg": tol_deg,
           "knobs": ("friction", "rolling_friction"), "wall_seconds": 8.0, "sample_fingerprint": "0" * 64}
    cal = CalibrationConfig(target_deg=target_deg, tol_deg=tol_deg)
    write_calibration(path, res, SceneConfig(), ShearConfig(normal_stresses=tuple(sigmas)), cal)
    return path


PAPER_TABLE3 = {"1": (0.13, 4.0), "2": (0.15, 4.0), "3": (0.17, 4.0),
                "4": (0.15, 0.0), "5": (0.15, 3.0), "6": (0.15, 4.0)}


# The packings' jitter (a 5 % spread, shared by every case on the packing: the pairs
# correlate) and each case's own small departure on it (zero mean over the packings, so
# every paired change's mean is the paper's).
REPLICATE_JITTER = (0.0, 0.025, -0.025, 0.012, -0.012)
CASE_JITTER = 0.004
CASE_PATTERNS = ((1, -1, 1, -1, 0), (-1, 1, 0, 1, -1), (0, 1, -1, -1, 1))


def _case_jitter(k, index, n):
    if n < len(CASE_PATTERNS[0]):
        return 0.0
    return CASE_JITTER * CASE_PATTERNS[index % len(CASE_PATTERNS)][k % len(CASE_PATTERNS[0])]


def make_study(root, cases=PAPER_TABLE3, replicates=REPLICATE_JITTER, baseline="2", all_cases=True):
    """Bed, shear and the artefacts of every distinct case under ``root``; returns the paths,
    ``{case name: artefact}`` (case 6 shares case 2's artefact) and ``{case name:
    [artefact per replicate]}``: every case on the same packings (one per jitter of
    ``replicates``, each on its own bed seed), or with ``all_cases`` False only the
    baseline's (and the cases sharing it), the others on one."""
    from leakdem.naming import case_key
    from pathlib import Path
    root = Path(root)
    (root / "cases").mkdir(parents=True, exist_ok=True)
    bed = make_bed(root / "bed.h5")
    shear = make_shear(root / "shear.h5")
    calibration = make_calibration(root / "calibration.h5")
    mapping, reps = {}, {}
    base = cases.get(baseline)
    distinct = list(dict.fromkeys(cases.values()))
    for name, (W, gwl) in cases.items():
        n = len(replicates) if (all_cases or (W, gwl) == base) else 1
        index = distinct.index((W, gwl))
        paths = []
        for k in range(n):
            key = case_key({"defect_width": W, "gwl": gwl}, k)
            p = root / "cases" / f"{key}.h5"
            if not p.exists():
                jitter = replicates[k] + _case_jitter(k, index, n) if n > 1 else 0.0
                make_case(p, name, W, gwl, gwl_max=4.0, seed=k + 1, jitter=jitter)
            paths.append(p)
        mapping[name] = paths[0]
        reps[name] = paths
    return {"bed": bed, "shear": shear, "calibration": calibration, "cases": mapping, "replicates": reps}
