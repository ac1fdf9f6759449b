"""A tiny scene for the stability tests: a 1.0 m x 0.6 m box with a 0.3 m pipe (crown at
0.35 m, 8 mean diameters of cover), disks at particle_scale 2 (about 600 of them); the bed
is generated once per session in about a second, each short case in about a second."""
import copy

import pytest
import yaml

from leakdem.config import RunConfig
from leakdem.scenes.bed import generate_bed, write_bed

TINY = {
    "geometry": {"width": 1.0, "height": 0.6, "pipe_x": 0.5, "pipe_z": 0.2, "pipe_diameter": 0.3},
    "particles": {"particle_scale": 2.0},
    # The bed is made here with the contact section as written (no calibration artefact).
    "contact": {"source": "table2"},
    "bed": {"stress_cell": 0.1, "seed": 5, "expansion_steps": 5000, "max_steps": 100000,
            "porosity_tolerance": 0.01},
    # Checkpoints every 0.01 s, so an instability injected after the first one has a
    # second checkpoint due before the periodic energy check catches it.
    "leakage": {"duration": 0.2, "output_interval": 0.01, "checkpoint_interval": 0.01,
                "stress_cell": 0.1, "fabric_region": [0.2, 0.8, 0.35, 0.6],
                "scale_opening_with_particles": False},
    # 0.27 m = 9 mean diameters: above leakage.jam_ratio, so it erodes without a warning.
    "cases": {"dry": {"defect_width": 0.27, "gwl": 0.0}, "wet": {"defect_width": 0.27, "gwl": 0.6}},
}


class Tiny:
    """The tiny bed and a way to make run configs around it."""

    def __init__(self, root, bed, report, raw):
        self.root = root
        self.bed = bed
        self.report = report
        self.raw = raw

    @property
    def width(self) -> float:
        return self.raw["cases"]["dry"]["defect_width"]

    def config(self, cases=None, **leakage) -> dict:
        raw = copy.deepcopy(self.raw)
        if cases is not None:
            raw["cases"] = cases
        raw["leakage"].update(leakage)
        return raw

    def run(self, cases=None, **leakage) -> RunConfig:
        return RunConfig.from_dict(self.config(cases, **leakage))

    def config_file(self, name, cases=None, **leakage):
        path = self.root / name
        path.write_text(yaml.safe_dump(self.config(cases, **leakage)))
        return path


@pytest.fixture(scope="session")
def tiny(tmp_path_factory):
    root = tmp_path_factory.mktemp("stability")
    run = RunConfig.from_dict(TINY)
    sim, report = generate_bed(run.scene)
    bed = root / "bed.h5"
    write_bed(bed, sim, run.scene, report, raw_config=TINY)
    return Tiny(root, bed, report, TINY)
