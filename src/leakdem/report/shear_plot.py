"""Figure 5: direct-shear curves and the Mohr-Coulomb envelope (claim C1)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..io import save_figure


def plot_shear(shear_h5_path, png_path, dpi=150):
    """Draw Figure 5 from a ``leakdem-shear`` artefact into ``png_path``.

    Left: shear stress (kPa) against shear displacement (mm), one curve per normal stress
    (the half-rate check dotted). Right: peak shear stress against normal stress, the
    fitted Mohr-Coulomb line (phi, c, R^2 in the legend) and the laboratory envelope
    (28.9 deg, c = 3.67 kPa) dashed. Returns the path written.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..artefacts import SHEAR
    from ..artefacts.shear import read_shear

    tests, _, attrs, summary = read_shear(shear_h5_path, SHEAR)
    main = sorted((t for t in tests if not t["rate_check"]), key=lambda t: t["sigma_n"])
    slow = [t for t in tests if t["rate_check"]]
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11.5, 4.6), gridspec_kw={"width_ratios": [1.35, 1]})
    colours = plt.cm.viridis(np.linspace(0.05, 0.85, len(main)))
    for t, col in zip(main, colours):
        ax.plot(1e3 * t["u"], 1e-3 * t["tau"], color=col, lw=1.3,
                label=f"$\\sigma_n$ = {t['sigma_n'] / 1e3:.0f} kPa")
        ax.plot(1e3 * t["u_peak"], 1e-3 * t["peak"], "o", color=col, ms=5)
    for t in slow:
        ax.plot(1e3 * t["u"], 1e-3 * t["tau"], ":", color="k", lw=1.0,
                label=f"{t['sigma_n'] / 1e3:.0f} kPa, half rate "
                      f"(peak {100 * summary.get('rate_check_peak_change', float('nan')):+.1f} %)")
    ax.set_xlabel("shear displacement (mm)")
    ax.set_ylabel("shear stress (kPa)")
    ax.set_xlim(left=0)
    ax.set_ylim(0, 1.4e-3 * max(t["peak"] for t in tests))  # room for the legend above the curves
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right", ncol=2)
    mu, mur = summary.get("friction"), summary.get("rolling_friction")
    ax.set_title(f"direct shear, $\\mu$ = {mu:.3g}, $\\mu_r$ = {mur:.3g}, "
                 f"n = {summary['sample_porosity']:.3f}, {int(summary['n_particles'])} disks", fontsize=9)

    sig = np.array([t["sigma_n"] for t in main])
    pk = np.array([t["peak"] for t in main])
    phi, c, r2 = summary["friction_angle_deg"], summary["cohesion_pa"], summary["r2"]
    s_line = np.linspace(0.0, 1.1 * sig.max(), 50)
    ax2.plot(sig / 1e3, pk / 1e3, "o", color="C3", label="peaks (model)")
    ax2.plot(s_line / 1e3, (c + s_line * math.tan(math.radians(phi))) / 1e3, "-", color="C3",
             label=f"fit: $\\varphi$ = {phi:.2f}$^\\circ$, c = {c / 1e3:.2f} kPa, $R^2$ = {r2:.4f}")
    lab_phi = summary.get("lab_friction_angle_deg", 28.9)
    lab_c = summary.get("lab_cohesion_pa", 3.67e3)
    ax2.plot(s_line / 1e3, (lab_c + s_line * math.tan(math.radians(lab_phi))) / 1e3, "--", color="k",
             label=f"lab: $\\varphi$ = {lab_phi:.1f}$^\\circ$, c = {lab_c / 1e3:.2f} kPa")
    paper = summary.get("paper_friction_angle_deg", 30.65)
    ax2.plot([], [], " ", label=f"paper's model: $\\varphi$ = {paper:.2f}$^\\circ$ (C1: {lab_phi:.1f} "
                                f"$\\pm$ {summary.get('acceptance_deg', 2.0):.0f}$^\\circ$)")
    ax2.set_xlabel("normal stress (kPa)")
    ax2.set_ylabel("peak shear stress (kPa)")
    ax2.set_xlim(0, 1.1 * sig.max() / 1e3)
    ax2.set_ylim(bottom=0)
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8, loc="upper left")
    ax2.set_title("Mohr-Coulomb envelope of the peaks"
                  + (" (calibrated)" if "calibration_converged" in summary else ""), fontsize=9)
    fig.tight_layout()
    png_path = Path(png_path)
    png_path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, png_path, dpi)
    plt.close(fig)
    return png_path
