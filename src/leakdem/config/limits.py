"""The checks every configuration section shares: a section built from a mapping (unknown
keys and wrong types refused by name), the allowed range of every scalar key (``LIMITS``)
and the allowed names (``CHOICES``), and the keys that were retired."""

import dataclasses
import math
import typing
from dataclasses import dataclass

import yaml

from ..errors import ConfigError
from ..seepage.coupling import FORCE_MODELS as _SEEPAGE_FORCE_MODELS
from ..seepage.coupling import POROSITY_METHODS as _SEEPAGE_POROSITY_METHODS
from ..seepage.coupling import SOLVERS as _SEEPAGE_SOLVERS
from ..seepage.coupling import TOP_BOUNDARIES as _SEEPAGE_TOP_BOUNDARIES
from ..seepage.flow_law import FLOW_LAWS as _SEEPAGE_FLOW_LAWS


def _type_ok(value, tp) -> bool:
    origin = typing.get_origin(tp)
    if tp is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if tp is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if tp is bool:
        return isinstance(value, bool)
    if tp is str:
        return isinstance(value, str)
    if origin in (tuple, list):
        return isinstance(value, (list, tuple))
    if origin is typing.Union:
        return any(_type_ok(value, a) for a in typing.get_args(tp))
    if tp is type(None):
        return value is None
    return True


# Keys a later version removed, each with the value whose behaviour the code kept (None:
# the key acted only through a switch listed with its value). A config that sets one is
# refused with the reason; a results folder recorded with the kept behaviour is accepted
# as it is (``leakdem.profiles.settings_differences``).
RETIRED_KEYS = {"dem.sleep": False, "dem.sleep_displacement": None, "dem.sleep_force": None,
                "dem.sleep_dwell": None, "convergence.sleep_factor": None}
RETIRED_WHY = ("nothing: sleeping bodies were removed after revision 62e49f6 (they moved results beyond the "
               "noise and saved nothing; manual, The model, 'Sleeping bodies: removed'); delete the key")


def refuse_retired_keys(raw: dict) -> None:
    """Refuse any ``RETIRED_KEYS`` entry set in the raw config mapping, by name."""
    for key in RETIRED_KEYS:
        section, name = key.split(".", 1)
        block = (raw or {}).get(section)
        if isinstance(block, dict) and name in block:
            raise ConfigError(key, block[name], RETIRED_WHY)


def section_from_dict(cls, data, section: str):
    """Build dataclass ``cls`` from mapping ``data`` (missing keys take defaults)."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(section, data, "a mapping of keys to values")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    for key, value in data.items():
        if key not in names:
            if f"{section}.{key}" in RETIRED_KEYS:
                raise ConfigError(f"{section}.{key}", value, RETIRED_WHY)
            raise ConfigError(f"{section}.{key}", value, f"one of the keys {sorted(names)}")
        if not _type_ok(value, hints[key]):
            raise ConfigError(f"{section}.{key}", value, f"a value of type {hints[key]}")
    kwargs = {k: (float(v) if hints[k] is float else v) for k, v in data.items()}
    if any(isinstance(v, list) for v in kwargs.values()):
        kwargs = {k: (tuple(v) if isinstance(v, list) else v) for k, v in kwargs.items()}
    return cls(**kwargs)


@dataclass(frozen=True)
class Limit:
    """The allowed range of one scalar key: ``low`` / ``high`` (None: open), each bound
    inclusive or strict; ``text`` says it in words (generated when empty)."""

    low: float | None = None
    high: float | None = None
    low_strict: bool = False
    high_strict: bool = False
    text: str = ""

    def ok(self, v) -> bool:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            return False
        if self.low is not None and not (v > self.low if self.low_strict else v >= self.low):
            return False
        if self.high is not None and not (v < self.high if self.high_strict else v <= self.high):
            return False
        return True

    def describe(self) -> str:
        if self.text:
            return self.text
        if self.low is not None and self.high is not None:
            return (f"a number in {'(' if self.low_strict else '['}{self.low:g}, {self.high:g}"
                    f"{')' if self.high_strict else ']'}")
        if self.low is not None:
            return f"a finite number {'>' if self.low_strict else '>='} {self.low:g}"
        return f"a finite number {'<' if self.high_strict else '<='} {self.high:g}"

    def schema(self) -> dict:
        """The JSON-schema keywords of this range."""
        out = {}
        if self.low is not None:
            out["exclusiveMinimum" if self.low_strict else "minimum"] = self.low
        if self.high is not None:
            out["exclusiveMaximum" if self.high_strict else "maximum"] = self.high
        return out


def _gt(v, text=""):
    return Limit(low=v, low_strict=True, text=text)


def _ge(v, text=""):
    return Limit(low=v, text=text)


_INT1 = "an integer >= 1"

# The one table of every bounded scalar key's range. The dataclasses below check it
# (``check_limits``); the schema (workflow/schemas/config.schema.yaml) carries the same
# minimum / maximum keywords, and ``python -m leakdem.docs --check`` (run by the test
# suite) fails when the two disagree; the README's configuration table shows them.
# Cross-key rules (r_min <= r_max, n_min < n_max, the pipe inside the box, ...) stay in
# the dataclasses and in ``RunConfig.from_dict``.
LIMITS = {
    "geometry.width": _gt(0), "geometry.height": _gt(0), "geometry.pipe_diameter": _gt(0),
    "geometry.pipe_wall_thickness": _ge(0, "a thickness >= 0 m, below the pipe's outer radius"),
    "particles.r_min": _gt(0), "particles.r_max": _gt(0), "particles.particle_scale": _gt(0),
    "particles.density": _gt(0),
    "dem.timestep_safety": Limit(0.0, 1.0, low_strict=True, text="a fraction in (0, 1]"),
    "dem.skin_factor": _gt(0),
    "dem.threads": _ge(0, "0 (default) or a positive thread count"),
    # Below hexagonal close packing (1 - pi / (2 sqrt 3) = 0.093) no disk packing of this
    # size range exists; above 0.3 a 2D bed is not stable under gravity.
    "bed.porosity": Limit(0.0931, 0.30, text="a 2D porosity in [0.0931, 0.30] (hexagonal close packing "
                                             "to a loose stable bed)"),
    "bed.porosity_tolerance": Limit(0.0, 0.1, True, True, "a tolerance in (0, 0.1)"),
    "bed.local_damping": Limit(0.0, 1.0, high_strict=True, text="a coefficient in [0, 1)"),
    "bed.ratio_tolerance": _gt(0),
    "bed.wall_friction": _ge(0, "a coefficient >= 0"),
    "bed.expansion_steps": _ge(1, _INT1), "bed.max_steps": _ge(1, _INT1), "bed.n_layers": _ge(1, _INT1),
    "bed.stress_cell": _gt(0),
    "shear.shear_velocity": _gt(0, "a value > 0"), "shear.max_displacement": _gt(0, "a value > 0"),
    "shear.servo_alpha": _gt(0, "a value > 0"), "shear.servo_tolerance": _gt(0, "a value > 0"),
    "shear.shear_band_diameters": _gt(0, "a value > 0"),
    "calibration.target_deg": Limit(0.0, 90.0, True, True, "an angle in (0, 90) deg"),
    "calibration.tol_deg": _gt(0, "a tolerance > 0 deg"),
    "calibration.max_trials": _ge(1, _INT1),
    "leakage.duration": _ge(0, "seconds >= 0 (0: use paper_steps)"),
    "leakage.output_interval": _gt(0), "leakage.checkpoint_interval": _gt(0), "leakage.stress_cell": _gt(0),
    "leakage.stress_fine_cell": _gt(0),
    "leakage.time_exponent": _gt(0, "an exponent > 0"),
    "leakage.surface_bin_diameters": _gt(0), "leakage.settlement_threshold_diameters": _gt(0),
    "leakage.surge_rise": _gt(0), "leakage.jam_ratio": _gt(0),
    "leakage.min_opening_diameters": _ge(0, "a number of mean diameters >= 0 (0: off)"),
    "leakage.snapshots": _ge(4, "at least 4 snapshots"),
    "leakage.replicates": _ge(1, _INT1),
    "leakage.replicate_duration": _ge(0, "a duration >= 0 s (0: every realisation runs the whole leakage)"),
    "seepage.cell_far_diameters": _gt(0), "seepage.cell_defect_diameters": _gt(0),
    "seepage.refine_radius": _ge(0, "a distance >= 0 m"),
    "seepage.C0": _gt(0), "seepage.rho_w": _gt(0), "seepage.mu": _gt(0),
    "seepage.n_min": Limit(0.0, 1.0, True, True, "a porosity bound in (0, 1)"),
    "seepage.n_max": Limit(0.0, 1.0, True, True, "a porosity bound in (0, 1)"),
    "seepage.kernel_diameters": _gt(0),
    "seepage.coupling_interval": _ge(1, "an integer >= 1 step"),
    "seepage.porosity_tol": Limit(0.0, 1.0, high_strict=True, text="a porosity change in [0, 1) (0: off)"),
    "seepage.porosity_check_interval": _ge(1, "an integer >= 1 step"),
    "seepage.tolerance": Limit(0.0, 1e-4, low_strict=True, text="a relative residual in (0, 1e-4]"),
    "seepage.top_flux": _ge(0, "a Darcy flux >= 0 m/s into the domain (> 0 with top_boundary flux or "
                               "recharge, 0 with head)"),
    "seepage.ergun_tolerance": Limit(0.0, 1.0, True, True, "a relative change of K_eff in (0, 1)"),
    "seepage.ergun_max_iterations": _ge(1, _INT1),
    "sweep.replicates": _ge(1, _INT1),
    # A case's own key (schema: cases.<name>.defect_angle); +-180 deg are both the invert.
    "cases.defect_angle": Limit(-180.0, 180.0, text="an angle in [-180, 180] deg from the crown "
                                                    "(positive towards +x)"),
    # Checked by the study's own section (leakdem.studies.convergence.ConvergenceConfig).
    "convergence.replicates": _ge(2, "an integer >= 2"),
    "convergence.tolerance": Limit(0.0, 1.0, True, True, "a fraction in (0, 1)"),
    "convergence.duration_fraction": Limit(0.0, 1.0, low_strict=True, text="a fraction in (0, 1]"),
    # Checked by the ladder's own section (leakdem.studies.ladder.LadderConfig).
    "ladder.replicates": _ge(1, _INT1),
    "ladder.paper_duration": _gt(0, "paper seconds > 0"),
    "ladder.anchor_particle_scale": _gt(0, "a particle scale > 0"),
    "ladder.anchor_paper_duration": _gt(0, "paper seconds > 0"),
    "ladder.anchor_checkpoint_interval": _gt(0, "scaled seconds > 0"),
}

# The keys that take names, and the names they take (contact.dashpot_mode and
# contact.source are the contact model's own: ``leakdem.dem.model``).
CHOICES = {
    "leakage.time_scaling": ("none", "beverloo", "power"),
    # the seepage model's own names (leakdem.seepage.coupling), so the two cannot drift
    "seepage.porosity_method": _SEEPAGE_POROSITY_METHODS,
    "seepage.force_model": _SEEPAGE_FORCE_MODELS,
    "seepage.solver": _SEEPAGE_SOLVERS,
    "seepage.top_boundary": _SEEPAGE_TOP_BOUNDARIES,
    "seepage.law": _SEEPAGE_FLOW_LAWS,
}


def check_limits(section: str, obj) -> None:
    """Refuse any key of ``section`` outside its ``LIMITS`` range or ``CHOICES``, naming the
    key, the value and what is allowed."""
    prefix = section + "."
    for key, lim in LIMITS.items():
        if key.startswith(prefix):
            v = getattr(obj, key[len(prefix):])
            if not lim.ok(v):
                raise ConfigError(key, v, lim.describe())
    for key, names in CHOICES.items():
        if key.startswith(prefix):
            v = getattr(obj, key[len(prefix):])
            if v not in names:
                raise ConfigError(key, v, f"one of {sorted(names)}")
