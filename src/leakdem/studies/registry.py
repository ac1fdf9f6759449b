"""Every study and its run outputs (see the package docstring)."""
from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ConfigError


@dataclass(frozen=True)
class RunOutput:
    """One file a study's run writes (``source``, relative to the repository; None where
    nothing in the tree writes it any more) and keeps as ``docs/runs/<name>``."""

    name: str
    source: str | None
    what: str = ""


@dataclass(frozen=True)
class Study:
    """A study: ``command`` runs it from the repository root (a Snakemake target or a
    leakdem command), ``reads`` says what it needs
    first, ``code`` where it lives, ``pages`` the manual pages that show its outputs."""

    name: str
    summary: str
    command: tuple[str, ...]
    outputs: tuple[RunOutput, ...]
    pages: tuple[str, ...]
    code: str
    reads: str = ""
    aliases: tuple[str, ...] = field(default_factory=tuple)

    @property
    def command_text(self) -> str:
        return " ".join(self.command)


D = "results/default"
# The verification gallery's scenes (leakdem.verify.SCENES), each drawing results/verify/<scene>.png.
VERIFY_SCENES = ("restitution", "incline", "darcy_layers", "potential_flow", "fluidisation", "silo", "trapdoor",
                 "repose")
_SMK = ("snakemake", "-j2")

STUDIES: dict[str, Study] = {s.name: s for s in (
    Study("reproduction", "the paper's six cases on five packings, their figures and the claims",
          ("make", "reproduce"),
          (RunOutput("claims_default.md", f"{D}/claims.md", "the claims table"),
           RunOutput("claims_vs_horizon_default.png", f"{D}/claims_vs_horizon.png", "claims against the horizon"),
           RunOutput("fig06_default.png", f"{D}/figures/fig06_flow_field.png", "Figure 6, the flow field"),
           RunOutput("fig07_default.png", f"{D}/figures/fig07_displacement_maps.png", "Figure 7, displacements"),
           RunOutput("peak_location.md", f"{D}/peak_location.md", "where the domain stress peak lies")),
          ("reproduction", "developers"), "leakdem.report", "nothing: the default workflow"),
    Study("default-run", "wall time, cost per part and noise floor of the default run",
          _SMK + ("default_run",),
          (RunOutput("default_run.md", f"{D}/default_run.md", "the default run's record"),
           RunOutput("default_run_amd.md", None, "the same on a second host, at revision b74b10f")),
          ("reproduction", "robustness", "tutorial/first-run"), "leakdem.studies.default_run (rule default_run)",
          "a finished default run (make reproduce, which writes its wall seconds) and its benchmark files"),
    Study("convergence", "each knob that buys speed against its finest value, with the packings' noise floor",
          _SMK + ("convergence",),
          (RunOutput("convergence_default.md", f"{D}/convergence/convergence.md"),
           RunOutput("convergence_default.png", f"{D}/convergence/convergence.png")),
          ("speed",), "leakdem.studies.convergence", "the profile's calibration and beds"),
    Study("ladder", "the baseline at a series of particle scales carried to the paper's disks; the time law",
          _SMK + ("ladder",),
          (RunOutput("ladder.md", f"{D}/ladder/ladder.md"), RunOutput("ladder.png", f"{D}/ladder/ladder.png"),
           RunOutput("ladder.csv", f"{D}/ladder/ladder.csv"),
           RunOutput("ladder_claims.md", f"{D}/ladder/ladder_claims.md"),
           RunOutput("discretisation.csv", f"{D}/ladder/discretisation.csv", "the claims' discretisation table")),
          ("reproduction", "speed"), "leakdem.studies.ladder, leakdem.studies.ladder_claims, leakdem.studies.time_law",
          "the profile's calibration; its own case 2 at its scale"),
    Study("change-ladder", "each change between cases carried down the ladder: its own discretisation error",
          _SMK + ("change_ladder",),
          (RunOutput("change_ladder.md", f"{D}/ladder/change/change_ladder.md"),
           RunOutput("change_discretisation.csv", f"{D}/ladder/change/change_discretisation.csv",
                     "the claims' table of changes")),
          ("reproduction", "claims"), "leakdem.studies.change_ladder", "the ladder's beds and runs, the profile's cases",
          aliases=("change_ladder",)),
    Study("anchor", "the baseline at the paper's disks against the ladder's prediction",
          _SMK + ("anchor",),
          (RunOutput("anchor.md", f"{D}/ladder/anchor/anchor.md"), RunOutput("anchor.csv", f"{D}/ladder/anchor/anchor.csv"),
           RunOutput("anchor.png", f"{D}/ladder/anchor/anchor.png")),
          ("reproduction",), "leakdem.studies.anchor", "the ladder's runs"),
    Study("shoulder-height", "how high the shoulder stress sits (C5)",
          _SMK + ("shoulder_height",),
          (RunOutput("shoulder_height.md", f"{D}/shoulder_height.md"),), ("reproduction",),
          "leakdem.studies.shoulder_height (rule shoulder_height)", "the default run's baseline packings"),
    Study("inlet", "the seepage inlet: the profile's own against the other inlets at the water table",
          _SMK + ("inlet",),
          (RunOutput("inlet_study.md", f"{D}/inlet/inlet_study.md"),), ("layers",), "leakdem.studies.inlet (rule inlet)",
          "the profile's bed, calibration and first baseline packing"),
    Study("mesh-convergence", "the fluid mesh per porosity method (centre, kernel) on a bed of its own at scale 5",
          _SMK + ("mesh_convergence",),
          (RunOutput("mesh_convergence.md", f"{D}/mesh_convergence/mesh_convergence.md"),), ("speed",),
          "leakdem.studies.mesh_convergence (rule mesh_convergence)", "the profile's settings and calibration",
          aliases=("mesh_convergence",)),
    Study("layered", "the layered example against its uniform counterpart, case by case",
          _SMK + ("layered",),
          (RunOutput("layered.md", "results/layered.md"),), ("layers",), "leakdem.studies.layered (rule layered)",
          "the cases of config/examples/two_layer.yaml and two_layer_uniform.yaml (each by its own "
          "`snakemake -j2 --configfile`)"),
    Study("inflow-mesh", "the fluid mesh's own error in the inflow, on frozen packings",
          _SMK + ("inflow_mesh",),
          (RunOutput("inflow_mesh.md", f"{D}/inflow_mesh.md"),), ("speed",), "leakdem.studies.inflow_mesh (rule inflow_mesh)",
          "the default run's case 2 and the convergence study's mesh variants"),
    Study("jamming", "does the crown opening jam: its probability over bed seeds, per opening and water table",
          _SMK + ("crown_jam",),
          (RunOutput("jam.md", f"{D}/jamming/crown/jam.md", "per setting: jammed beds and the Wilson interval"),
           RunOutput("jam_runs.csv", f"{D}/jamming/crown/jam.csv", "one row per run")),
          ("jamming",), "leakdem.studies.crown_jam (rule crown_jam)", "the profile's config and calibration",
          aliases=("crown_jam", "crown-jam")),
    Study("jamming-choices", "which modelling choice the paper leaves open moves the crown opening's jamming",
          _SMK + ("crown_jam_choices",),
          (RunOutput("jam_choices.md", f"{D}/jamming/choices/jam.md", "per choice: jammed beds and the Wilson interval"),
           RunOutput("jam_choices_runs.csv", f"{D}/jamming/choices/jam.csv", "one row per run")),
          ("jamming",), "leakdem.studies.crown_jam (rule crown_jam_choices)", "the profile's config and calibration",
          aliases=("crown_jam_choices",)),
    Study("jamming-width", "the opening width, in mean diameters, below which arches stop a dry bed's erosion",
          _SMK + ("jamming_width",),
          (RunOutput("jamming_width.csv", "results/jamming/jamming.csv"),), ("jamming",),
          "leakdem.studies.jamming_width (rule jamming_width)", "nothing: a scene of its own"),
    Study("grace-period", "SIGTERM to exit on a case with water: the grace period a batch system must give",
          _SMK + ("grace_period",),
          (RunOutput("grace_period.md", f"{D}/grace_period.md"),), ("robustness",),
          "leakdem.studies.grace_period (rule grace_period)", "the profile's config, first bed and calibration"),
    Study("verify", "the verification scenes against their laws", _SMK + ("verify",),
          (RunOutput("verify.md", "results/verify/verify.md"),
           *(RunOutput(f"verify_{scene}.png", f"results/verify/{scene}.png", f"the {scene} scene's plot")
             for scene in VERIFY_SCENES)),
          ("verification",), "leakdem.verify (rule verify)", "nothing"),
    Study("model-reading", "the paper's model read two ways: where the pipe sits, what drives the water",
          _SMK + ("model_reading",),
          (RunOutput("model_reading.md", "results/model_reading.md"),
           RunOutput("model_reading.csv", "results/model_reading.csv")),
          ("reproduction",), "leakdem.studies.model_reading (rule model_reading)",
          "the default's cases beside those of config/studies/axis_head.yaml and crown_head.yaml (each by "
          "`snakemake -j2 --configfile config/studies/<name>.yaml`) and an Ergun case (leakdem case with "
          "seepage.law ergun on the default's first bed) in results/ergun"),
    Study("pfc-circles", "the stresses read on the paper's measurement circles",
          _SMK + ("pfc_circles",),
          (RunOutput("pfc_circles.md", f"{D}/pfc_circles.md"),
           RunOutput("pfc_circles_crown.md", "results/crown_head/pfc_circles.md",
                     "the crown reading: the same target with --configfile config/studies/crown_head.yaml")),
          ("reproduction",), "leakdem.studies.pfc_circles (rule pfc_circles)", "a finished profile's cases"),
    Study("disjoint-seeds", "the default's ensemble again on disjoint packings, its verdicts beside the default's",
          _SMK + ("results/disjoint_seeds/claims.csv", "--configfile", "config/studies/disjoint_seeds.yaml"),
          (RunOutput("claims_disjoint_seeds.md", "results/disjoint_seeds/claims.md"),
           RunOutput("claims_seeds.md", "results/claims_seeds.md", "leakdem claims-compare of the two")),
          ("reproduction",), "leakdem.studies.compare_claims", "the default's claims.csv"),
    Study("examples", "the example profiles' variation figures V1-V4",
          _SMK + ("--configfile", "config/examples/shoulder_defect.yaml"),
          (RunOutput("figV1_shoulder_defect.png", "results/shoulder_defect/figures/figV1_settlement_by_defect.png"),
           RunOutput("figV2_shoulder_defect.png", "results/shoulder_defect/figures/figV2_erosion_by_defect.png"),
           RunOutput("figV3_two_layer.png", "results/two_layer/figures/figV3_layers_map.png"),
           RunOutput("figV4_two_layer.png", "results/two_layer/figures/figV4_eroded_by_layer.png")),
          ("defects", "layers"), "leakdem.report.figures",
          "nothing (config/examples/two_layer.yaml makes V3 and V4 the same way)"),
    Study("bench", "DEM throughput, and LAMMPS on the same bed where it is installed", ("make", "bench"),
          (RunOutput("bench.json", "docs/runs/bench.json", "written in place by leakdem bench --json"),
           RunOutput("lammps_same_bed.csv", "docs/runs/lammps_same_bed.csv",
                     "written in place by benchmarks/lammps_same_bed.py")),
          ("speed",), "leakdem.bench, benchmarks/lammps_same_bed.py", "nothing (it caches its own beds)"),
)}


def study(name: str) -> Study:
    """The study of that name, of an alias, or of its Snakemake target's name (``_`` for ``-``)."""
    for s in STUDIES.values():
        if name in (s.name, s.name.replace("-", "_")) or name in s.aliases:
            return s
    raise ConfigError("study", name, f"one of {', '.join(STUDIES)}")


def run_outputs() -> list[tuple[Study, RunOutput]]:
    return [(s, o) for s in STUDIES.values() for o in s.outputs]


def collect(root=".", runs_dir="docs/runs", log=print) -> tuple[list[str], list[str]]:
    """Copy every finished run output into ``runs_dir``: ``(copied, missing)`` by name; a
    missing one is left as it is, with the command that makes it."""
    root = Path(root)
    dst_dir = root / runs_dir
    copied, missing = [], []
    for s, o in run_outputs():
        if o.source is None:
            continue
        src, dst = root / o.source, dst_dir / o.name
        if src.resolve() == dst.resolve():
            continue  # written in place
        if src.is_file():
            shutil.copyfile(src, dst)
            copied.append(o.name)
            log(f"{o.source} -> {runs_dir}/{o.name}")
        else:
            missing.append(o.name)
            log(f"study {s.name}: {o.source} is missing (run '{s.command_text}'); {runs_dir}/{o.name} left as it is")
    return copied, missing
