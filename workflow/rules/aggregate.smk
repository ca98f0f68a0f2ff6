# Stage 5: per-run files -> one table per stage, before anything is fitted.


rule aggregate_statics:
    input:
        moduli=all_moduli(),
    output:
        statics=report(
            f"{TABLES}/statics.csv",
            caption="../report/statics.rst",
            category="Tables",
        ),
    log:
        logged(f"{TABLES}/statics.log"),
    script:
        "../scripts/aggregate_statics.py"


rule aggregate_quasistatic:
    input:
        timeseries=all_quasistatic_files("stress.h5"),
    output:
        quasistatic=report(
            f"{TABLES}/quasistatic.csv",
            caption="../report/quasistatic.rst",
            category="Tables",
        ),
        quasistatic_mean=report(
            f"{TABLES}/quasistatic_mean.csv",
            caption="../report/quasistatic_mean.rst",
            category="Tables",
        ),
    log:
        logged(f"{TABLES}/quasistatic.log"),
    script:
        "../scripts/aggregate_quasistatic.py"


rule aggregate_flow:
    input:
        timeseries=all_run_files("stress.h5"),
        final=all_run_files("final.data"),
    output:
        flow=report(
            f"{TABLES}/flow.csv", caption="../report/flow.rst", category="Tables"
        ),
        flow_mean=report(
            f"{TABLES}/flow_mean.csv",
            caption="../report/flow_mean.rst",
            category="Tables",
        ),
    log:
        logged(f"{TABLES}/flow.log"),
    params:
        ordering_threshold=config["ordering"]["threshold"],
    script:
        "../scripts/aggregate_flow.py"
