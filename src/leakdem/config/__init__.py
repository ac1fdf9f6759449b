"""Typed, validated configuration: one frozen dataclass per section.

A run's configuration is a nested mapping (YAML on disk). Each section is turned into its
dataclass by ``section_from_dict``, which rejects unknown keys and wrong types, naming
the key, the value and what is allowed. Physics code receives these objects, never a
raw mapping. ``limits``: the checks every section shares; ``scene``: the sections every
scene shares; ``run``: a whole run, its cases and the loader.
"""
from .limits import (_type_ok, RETIRED_KEYS, RETIRED_WHY, refuse_retired_keys, section_from_dict, Limit, _gt, _ge, _INT1, LIMITS, CHOICES, check_limits)  # noqa: F401
from .scene import (GeometryConfig, LAYER_KEYS, LAYER_CONTACT_KEYS, _layer_contact, _layer_from_dict, GroundLayer, ParticleConfig, DemConfig, BedConfig, ShearConfig, contact_from_dict, load_yaml, SceneConfig, PAPER_TIMESTEP_SAFETY, paper_timestep)  # noqa: F401
from .run import (PAPER_CASES, CaseSpec, _defect_pair, CALIBRATION_KNOBS, PAPER_SIMULATED_ANGLE_DEG, CalibrationConfig, SweepConfig, LeakageConfig, SeepageConfig, RunConfig, _SEEPAGE_SOURCE, _seepage_key, seepage_params, load_profile)  # noqa: F401
