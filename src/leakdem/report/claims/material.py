"""C1, the material: the direct-shear friction angle the micro-parameters were calibrated
to. It is the calibration's target, so it is an anchor of the table: stated, never counted."""
from __future__ import annotations

import json
import math

from ..study import Missing
from .core import LAB_PHI

PAPER_PHI = 30.65   # deg, the paper's simulated direct-shear angle (Sec. 2.2.3)


def layer_calibrations(study) -> str:
    """The ground layers calibrated on their own (the baseline case's contact record):
    listed beside C1, which judges the contact section's material, as the paper has one."""
    try:
        record = json.loads(study.baseline().attrs.get("contact_json", "{}"))
    except (Missing, json.JSONDecodeError):
        return ""
    out = []
    for layer in record.get("layers") or ():
        cal = layer.get("calibration")
        if cal:
            out.append(f"layer {layer.get('name', '?')} calibrated on its own grains: phi = {cal['phi_deg']:.2f} deg "
                       f"with mu = {layer['friction']:.4g}, mu_r = {layer['rolling_friction']:.4g} "
                       f"({cal['n_trials']} trials, {'converged' if cal['converged'] else 'NOT converged'} on "
                       f"{cal['target_deg']:g} +- {cal['tol_deg']:g} deg; not judged against the paper)")
    return ("; " + "; ".join(out)) if out else ""


def c1(study):
    s = study.shear_summary()  # the shear tests shear the contact section as written: Table 2
    if "friction_angle_deg" not in s:
        raise Missing("shear summary has no friction_angle_deg")
    phi_t2 = float(s["friction_angle_deg"])
    source = (study.config.get("contact") or {}).get("source")
    try:
        cal = study.calibration_summary()
    except Missing:
        if source == "calibrated":  # the profile's bed and cases ran on a calibration not given here
            raise
        cal = None
    if cal is not None:
        phi, tol = float(cal["phi_deg"]), float(cal["tol_deg"])
        mp = cal["chosen"]
        material = (f"calibrated phi = {phi:.2f} deg (c = {cal['c_pa'] / 1e3:.2f} kPa, R^2 = {cal['r2']:.3f}) "
                    f"with mu = {mp['friction']:.4g}, mu_r = {mp['rolling_friction']:.4g}, "
                    f"kn/ks = {mp['stiffness_ratio']:.4g} (knobs {', '.join(cal['knobs'])}; "
                    f"{cal['n_trials']} trials, {'converged' if cal['converged'] else 'NOT converged'} on "
                    f"{cal['target_deg']:g} +- {tol:g} deg)")
    else:  # contact.source table2: the material downstream is Table 2's own
        phi = phi_t2
        tol = float((study.config.get("calibration") or {}).get("tol_deg", 1.0))
        material = (f"no calibration (contact.source: {source or 'table2'}): the material is Table 2's, "
                    f"phi = {phi:.2f} deg")
    ok = abs(phi - PAPER_PHI) <= tol and abs(phi - LAB_PHI) <= 2.0
    material += layer_calibrations(study)
    return (f"{material}; Table 2's own angle {phi_t2:.2f} deg (c = {float(s.get('cohesion_pa', math.nan)) / 1e3:.2f}"
            f" kPa); |phi - 30.65| = {abs(phi - PAPER_PHI):.2f} deg (tolerance {tol:g}), |phi - 28.9| = "
            f"{abs(phi - LAB_PHI):.2f} deg (paper's acceptance 2); the calibration's target, so within its "
            "tolerance by construction"), ok


def model_phi(study):
    """The model's own friction angle: the calibrated material's, else the shear fit's."""
    try:
        cal = study.calibration_summary()
        return float(cal["phi_deg"]), "calibrated material"
    except (AttributeError, Missing, KeyError, TypeError):
        pass
    try:
        return float(study.shear_summary()["friction_angle_deg"]), "direct shear"
    except (Missing, KeyError):
        return math.nan, ""
