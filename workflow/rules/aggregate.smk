# Stage 4: per-run files -> one table per stage, before anything is fitted.


def all_moduli():
    return [MODULUS.format(law=law, phi=phi) for law, phi in product(LAWS, PHIS)]


def all_timeseries():
    return [RUN_DIR.format(**r) + "/stress.h5" for r in flow_grid()]


def all_final_states():
    return [RUN_DIR.format(**r) + "/final.data" for r in flow_grid()]


rule aggregate_statics:
    input:
        moduli=all_moduli(),
    output:
        statics=report(
            TABLES + "/statics.csv",
            caption="../report/statics.rst",
            category="Tables",
        ),
    log:
        LOGS + "/tables/statics.log",
    script:
        "../scripts/aggregate_statics.py"


rule aggregate_flow:
    input:
        timeseries=all_timeseries(),
        final=all_final_states(),
    output:
        flow=report(TABLES + "/flow.csv", caption="../report/flow.rst", category="Tables"),
        flow_mean=report(
            TABLES + "/flow_mean.csv", caption="../report/flow_mean.rst", category="Tables"
        ),
    log:
        LOGS + "/tables/flow.log",
    params:
        strain_steady=SHEAR["strain_steady"],
        ordering_threshold=config["ordering"]["threshold"],
    script:
        "../scripts/aggregate_flow.py"
