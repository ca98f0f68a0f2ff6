# Flow of soft particle glasses: from packings to master curves.
# See README.md; the physics is stated in docs/model.md.
from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


validate(config, "workflow/schemas/config.schema.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/paths.smk"
include: "workflow/rules/inputs.smk"
include: "workflow/rules/resources.smk"
include: "workflow/rules/params.smk"
include: "workflow/rules/packing.smk"
include: "workflow/rules/statics.smk"
include: "workflow/rules/quasistatic.smk"
include: "workflow/rules/shear.smk"
include: "workflow/rules/aggregate.smk"
include: "workflow/rules/fit.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/progress.smk"


# what the user sees: the progress line (logs/<campaign>/progress.txt), the summary
# (logs/<campaign>/summary.txt), where the logs are
onstart:
    start_progress()


onsuccess:
    summary.on_success(RESULTS, LOGS, all_tables() + all_figures())


onerror:
    summary.on_error(LOGS, log)


rule all:
    input:
        tables=all_tables(),
        figures=all_figures(),
