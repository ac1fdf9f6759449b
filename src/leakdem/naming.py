"""Names of the workflow's artefacts, derived from the parameters that define them.

A case artefact is named by the case's effective parameters (opening width at the
paper's scale, groundwater level, replicate index), so two cases with the same settings
(Table 3: case 6 = case 2) share one artefact and one simulation. The rest of the
configuration is the same for every case of a profile and lives in the profile's
folder (``results/<profile>/``).
"""
from __future__ import annotations

import math
import re

__all__ = ["case_key", "parse_case_key", "sigma_label", "case_keys", "sweep_case_name", "KEY_PATTERN",
           "SIGMA_PATTERN"]

# One opening part per defect: W<width>, then a<angle> (deg) when it is not at the crown;
# several openings are joined by '+'. A crown case's key is what it always was.
_OPENING = r"W[0-9.]+(?:a-?[0-9.]+)?"
KEY_PATTERN = rf"{_OPENING}(?:\+{_OPENING})*_gwl[0-9.]+_r[0-9]+"
SIGMA_PATTERN = r"[0-9]+(\.[0-9]+)?"


def _num(v: float) -> str:
    """A number as a short, exact-enough file-name part: 0.15 -> '0.15', 4.0 -> '4'."""
    v = float(v)
    if not math.isfinite(v) or v < 0:
        raise ValueError(f"a finite number >= 0 is needed in an artefact name; got {v!r}")
    s = f"{v:.10g}"
    if "e" in s:  # keep names free of exponents: 1e-05 -> 0.00001
        s = f"{v:.12f}".rstrip("0").rstrip(".")
    return s


def case_key(case_spec, replicate: int = 0) -> str:
    """The artefact key of one leakage case, e.g. ``W0.15_gwl4_r0``.

    Parameters
    ----------
    case_spec : CaseSpec or mapping
        Anything with ``defect_width`` (m, at the paper's scale) and ``gwl`` (m above
        the model bottom), as attributes or mapping keys.
    replicate : int
        Replicate (seed) index, >= 0.
    """
    get = case_spec.get if isinstance(case_spec, dict) else lambda k: getattr(case_spec, k)
    replicate = int(replicate)
    if replicate < 0:
        raise ValueError(f"replicate must be >= 0; got {replicate}")
    return f"{_openings(case_spec)}_gwl{_num(get('gwl'))}_r{replicate}"


def _angle(a: float) -> str:
    a = float(a)
    return ("-" if a < 0 else "") + _num(abs(a))


def _field(spec, key, default):
    v = spec.get(key, default) if isinstance(spec, dict) else getattr(spec, key, default)
    return default if v is None else v


def _openings(case_spec) -> str:
    """``W0.15`` (crown), ``W0.15a45`` (45 deg), ``W0.15a45+W0.15a-45`` (two openings)."""
    parts = [(_field(case_spec, "defect_width", None), _field(case_spec, "defect_angle", 0.0))]
    for d in _field(case_spec, "extra_defects", ()):
        parts.append((d["width"], d.get("angle", 0.0)) if isinstance(d, dict) else tuple(d))
    out = []
    for k, (w, a) in enumerate(parts):
        # the main opening at the crown has no angle part; an extra one always has one
        out.append(f"W{_num(w)}" + (f"a{_angle(a)}" if (float(a) != 0.0 or k > 0) else ""))
    return "+".join(out)


def parse_case_key(key: str) -> dict:
    """Inverse of :func:`case_key`: ``{'defect_width': m, 'gwl': m, 'replicate': int}``."""
    m = re.fullmatch(rf"({_OPENING}(?:\+{_OPENING})*)_gwl([0-9.]+)_r([0-9]+)", key)
    if not m:
        raise ValueError(f"not a case key (expected like 'W0.15_gwl4_r0'): {key!r}")
    ops = [re.fullmatch(r"W([0-9.]+)(?:a(-?[0-9.]+))?", part) for part in m.group(1).split("+")]
    out = {"defect_width": float(ops[0].group(1)), "gwl": float(m.group(2)), "replicate": int(m.group(3))}
    if ops[0].group(2) is not None:
        out["defect_angle"] = float(ops[0].group(2))
    if len(ops) > 1:
        out["extra_defects"] = [{"width": float(o.group(1)), "angle": float(o.group(2))} for o in ops[1:]]
    return out


def case_keys(cases: dict, replicates: int = 1) -> dict:
    """``{case name: [key of replicate 0, 1, ...]}`` in the config's order."""
    return {str(name): [case_key(spec, r) for r in range(int(replicates))]
            for name, spec in cases.items()}


def sweep_case_name(defect_width: float, gwl: float, defect_angle: float = 0.0) -> str:
    """The name of one point of a parameter sweep, e.g. ``sweep_W0.2_gwl3``, or
    ``sweep_W0.2a45_gwl3`` for an opening 45 deg from the crown.

    Unlike a case key it carries no replicate: a sweep case has ``sweep.replicates``
    artefacts, one key each."""
    angle = f"a{_angle(defect_angle)}" if float(defect_angle) != 0.0 else ""
    return f"sweep_W{_num(defect_width)}{angle}_gwl{_num(gwl)}"


def sigma_label(sigma_n: float) -> str:
    """A normal stress (Pa) as a file-name part: 100000.0 -> '100000', 12.5 -> '12.5'."""
    return _num(sigma_n)
