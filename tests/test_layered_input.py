"""Layered ground and the seepage top boundary: bad values are refused when the profile
loads, naming the key, the value and what is allowed."""
import copy

import pytest

from leakdem.config import RunConfig
from leakdem.errors import ConfigError

TWO = [{"thickness": 2.5, "r_min": 0.006, "r_max": 0.009},
       {"r_min": 0.012, "r_max": 0.018, "density": 1700.0}]

BAD_SEEPAGE = [
    ({"seepage": {"top_boundary": "inlet"}}, "seepage.top_boundary"),
    ({"seepage": {"top_boundary": "flux"}}, "seepage.top_flux"),             # flux needs a value
    ({"seepage": {"top_boundary": "flux", "top_flux": -1e-4}}, "seepage.top_flux"),
    ({"seepage": {"top_boundary": "recharge", "top_flux": -1e-4}}, "seepage.top_flux"),
    ({"seepage": {"top_flux": 1e-4}}, "seepage.top_flux"),                   # head reads none
    ({"seepage": {"top_boundary": "flux", "top_flux": "lots"}}, "seepage.top_flux"),
]


@pytest.mark.parametrize("patch, key", BAD_SEEPAGE, ids=[f"{k}-{i}" for i, (_, k) in enumerate(BAD_SEEPAGE)])
def test_bad_top_boundary_names_the_key(patch, key):
    with pytest.raises(ConfigError) as err:
        RunConfig.from_dict(copy.deepcopy(patch))
    assert key in str(err.value) and "expected" in str(err.value)


def test_good_top_boundaries_load():
    for top in ("flux", "recharge"):
        run = RunConfig.from_dict({"seepage": {"top_boundary": top, "top_flux": 1e-4}})
        p = run.case_seepage_params("2")
        assert p.top_boundary == top and p.top_flux == 1e-4
        assert p.z_top == (4.0 if top == "recharge" else min(run.cases["2"].gwl, 4.0))
    # Recharge feeds even the dry case (gwl 0): water enters at the surface.
    assert run.case_seepage_params("4").active


def _layers(*layers):
    return {"particles": {"layers": list(layers)}}


BAD_LAYERS = [
    (_layers({"top": 2.5}, {"top": 2.0}), "particles.layers[1].top"),            # overlapping
    (_layers({"top": 2.5}, {"top": 3.5}), "particles.layers[1].top"),            # stops short of the surface
    (_layers({"thickness": 2.5}, {"thickness": 2.0}), "particles.layers[1].top"),  # beyond the box
    (_layers({"top": 5.0}), "particles.layers[0].top"),                          # above the box
    (_layers({"name": "sand"}, {"top": 4.0}), "particles.layers[0].top"),          # only the last may omit both
    (_layers({"top": 2.0, "thickness": 2.0}, {}), "particles.layers[0].thickness"),
    (_layers({"thickness": -1.0}, {}), "particles.layers[0].thickness"),
    (_layers({"top": 2.0, "r_min": -0.006}, {}), "particles.layers[0].r_min"),
    (_layers({"top": 2.0, "r_min": 0.02, "r_max": 0.01}, {}), "particles.layers[0].r_min"),
    (_layers({"top": 2.0, "density": 0}, {}), "particles.layers[0].density"),
    (_layers({"top": 2.0}, {"colour": "red"}), "particles.layers[1].colour"),
    (_layers({"top": 0.04}, {}), "particles.layers[0].top"),                     # thinner than 3 grains
    (_layers("sand"), "particles.layers[0]"),
    ({"particles": {"layers": {"top": 2.0}}}, "particles.layers"),
]


@pytest.mark.parametrize("patch, key", BAD_LAYERS, ids=[f"{k}-{i}" for i, (_, k) in enumerate(BAD_LAYERS)])
def test_bad_layers_name_the_key(patch, key):
    with pytest.raises(ConfigError) as err:
        RunConfig.from_dict(copy.deepcopy(patch))
    assert key in str(err.value) and "expected" in str(err.value)


@pytest.mark.parametrize("key", ["friction", "rolling_friction", "e_star", "stiffness_ratio", "normal_damping"])
def test_a_contact_key_beside_the_layer_keys_is_refused_pointing_to_its_contact(key):
    with pytest.raises(ConfigError) as err:
        RunConfig.from_dict(_layers({"top": 2.0, key: 0.5}, {}))
    msg = str(err.value)
    assert f"particles.layers[0].{key}" in msg and "particles.layers[0].contact" in msg


BAD_LAYER_CONTACT = [
    ({"friction": -0.1}, "particles.layers[1].contact.friction", "[0.0, inf)"),
    ({"rolling_friction": "high"}, "particles.layers[1].contact.rolling_friction", "finite number"),
    ({"e_star": 0.0}, "particles.layers[1].contact.e_star", "(0.0, inf)"),
    ({"stiffness_ratio": -2.0}, "particles.layers[1].contact.stiffness_ratio", "(0.0, inf)"),
    ({"normal_damping": 1.0}, "particles.layers[1].contact.normal_damping", "[0.0, 1.0)"),
    ({"shear_damping": -0.5}, "particles.layers[1].contact.shear_damping", "[0.0, 1.0)"),
    ({"poisson_ratio": 0.5}, "particles.layers[1].contact.poisson_ratio", "[0.0, 0.5)"),
    ({"source": "lab"}, "particles.layers[1].contact.source", "one of"),
    ({"law": "hertz_mindlin"}, "particles.layers[1].contact.law", "one law for the whole ground"),
    ({"dashpot_mode": "slip_off"}, "particles.layers[1].contact.dashpot_mode", "one dashpot_mode"),
    ({"colour": "red"}, "particles.layers[1].contact.colour", "layer contact keys"),
    ("rough", "particles.layers[1].contact", "a mapping"),
]


@pytest.mark.parametrize("contact, key, allowed", BAD_LAYER_CONTACT,
                         ids=[f"{k.rsplit('.', 1)[-1]}-{i}" for i, (_, k, _) in enumerate(BAD_LAYER_CONTACT)])
def test_bad_per_layer_contact_names_key_value_and_what_is_allowed(contact, key, allowed):
    patch = _layers({"top": 2.0}, {"contact": contact})
    with pytest.raises(ConfigError) as err:
        RunConfig.from_dict(patch)
    msg = str(err.value)
    assert msg.startswith(f"{key} = ") and allowed in msg and "expected" in msg


def test_per_layer_contact_loads_into_one_material_per_layer():
    from leakdem.scenes.bed import ground_layers, scene_materials
    run = RunConfig.from_dict({**_layers({"top": 2.0}, {"contact": {"friction": 0.6, "e_star": 2e7}}),
                               "contact": {"source": "table2", "friction": 0.3}})
    mats = scene_materials(run.scene)
    assert mats.n == 2 and mats.models[0] == run.scene.contact
    assert mats.models[1].friction == 0.6 and mats.models[1].e_star == 2e7
    assert mats.models[1].rolling_friction == run.scene.contact.rolling_friction  # not overridden
    assert mats.pair(0, 1).friction == pytest.approx((0.3 * 0.6) ** 0.5)
    rec = ground_layers(run.scene)
    assert [L["contact"]["per_layer"] for L in rec] == [True, True]
    assert rec[1]["contact"]["friction"] == 0.6 and rec[1]["contact"]["overrides"] == {"friction": 0.6, "e_star": 2e7}
    # a layer's own contact inherits contact.source (calibrated: its own calibration)
    run2 = RunConfig.from_dict(_layers({"top": 2.0}, {"contact": {"friction": 0.6}}))
    assert scene_materials(run2.scene).models[1].source == "calibrated"


def test_layers_load_and_reach_the_seepage_model():
    run = RunConfig.from_dict({"particles": {"particle_scale": 3.0, "layers": copy.deepcopy(TWO)}})
    bands = run.scene.particles.bands(4.0)
    assert [(b[0], b[1]) for b in bands] == [(0.0, 2.5), (2.5, 4.0)]
    assert bands[1][2].density == 1700.0 and bands[0][2].density == 1800.0   # inherits particles.density
    p = run.case_seepage_params("2")
    # each band's own mean diameter (scaled) enters Kozeny-Carman: K ~ d^2
    assert p.grain_layers == ((0.0, 2.5, pytest.approx(0.045)), (2.5, 4.0, pytest.approx(0.09)))
    assert p.d_p == pytest.approx(0.045)
    assert p.conductivity_layers()[1][2] == pytest.approx(4.0)
    # uniform ground: no grain layers, today's seepage parameters
    assert RunConfig.from_dict({}).case_seepage_params("2").grain_layers == ()


def test_two_layer_example_profile_is_valid_for_schema_and_package():
    from pathlib import Path

    import yaml
    from snakemake.utils import validate

    repo = Path(__file__).resolve().parents[1]
    cfg = yaml.safe_load((repo / "config/examples/two_layer.yaml").read_text())
    validate(cfg, str(repo / "workflow/schemas/config.schema.yaml"))  # fills in the defaults
    run = RunConfig.from_dict(cfg)
    assert cfg["profile"] == "two_layer"
    bands = run.scene.particles.bands(run.scene.geometry.height)
    assert [b[2].name for b in bands] == ["sand", "fill"] and bands[0][1] == 2.5
