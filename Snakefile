# leakdem: the whole numerical study of Wang et al., Water 2025, 17, 3400, in one command.
#
#   snakemake -j2                                   # default reproduction (config/config.yaml)
#   snakemake -j2 --configfile config/smoke.yaml    # tiny end-to-end check, 1-2 min (README)
#   snakemake -j2 --configfile config/paper.yaml    # the paper's particle size and duration
#   snakemake -j2 sweep --configfile my-sweep.yaml  # a target goes BEFORE --configfile
#   snakemake -j2 ladder                            # particle-size ladder down to the paper's disks (hours)
#
# A profile file is complete on its own: with --configfile, config/config.yaml is NOT
# read, and every key the profile leaves out takes the schema default (which equals the
# package default). `--config key=value` still overrides single values on top.
# Everything a profile produces lies under results/<profile>/. A profile whose settings
# differ from the artefacts already there is refused before any job is planned (dry runs
# included); `--config overwrite=true` asks for the replacement.

from snakemake.utils import min_version, validate

min_version("9.0")

if not workflow.overwrite_configfiles:
    configfile: "config/config.yaml"

# A profile file without `profile:` would land in results/default/ (refused: leakdem.profiles).
from leakdem.profiles import require_profile_name
require_profile_name(config, " and ".join(map(str, workflow.overwrite_configfiles or ["config/config.yaml"])))

# `--config overwrite=true` arrives as a string.
if isinstance(config.get("overwrite"), str):
    config["overwrite"] = {"true": True, "false": False}.get(config["overwrite"].lower(), config["overwrite"])

# Case names may be written unquoted in YAML (1: ...): make them strings before checking.
if isinstance(config.get("cases"), dict):
    config["cases"] = {str(k): v for k, v in config["cases"].items()}
# A key a later version removed is refused with its reason, before the schema's plain
# "unexpected key".
from leakdem.config import refuse_retired_keys
refuse_retired_keys(config)
validate(config, "workflow/schemas/config.schema.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/shear.smk"
include: "workflow/rules/bed.smk"
include: "workflow/rules/cases.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/sweep.smk"
include: "workflow/rules/convergence.smk"
include: "workflow/rules/ladder.smk"
include: "workflow/rules/studies.smk"


rule all:
    default_target: True
    input:
        REPORT,
        CLAIMS,
        PEAK_LOCATION,
        FIGURE_FILES,
