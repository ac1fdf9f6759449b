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
