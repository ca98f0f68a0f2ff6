# Flow of soft particle glasses: from packings to master curves.
# See README.md; the physics is specified in MODEL.md of the project.
from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


validate(config, "workflow/schemas/config.schema.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/packing.smk"
include: "workflow/rules/statics.smk"
include: "workflow/rules/quasistatic.smk"
include: "workflow/rules/shear.smk"
include: "workflow/rules/aggregate.smk"
include: "workflow/rules/fit.smk"
include: "workflow/rules/figures.smk"


rule all:
    input:
        tables=all_tables(),
        figures=all_figures(),
