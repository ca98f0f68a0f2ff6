# Stage 5: fits with 95% confidence intervals: statics power laws in phi,
# Herschel-Bulkley flow curves, master curves.


rule fit_statics:
    input:
        statics=TABLES + "/statics.csv",
    output:
        fits=report(
            TABLES + "/fits_statics.csv", caption="../report/fits_statics.rst", category="Fits"
        ),
    log:
        LOGS + "/tables/fits_statics.log",
    script:
        "../scripts/fit_statics.py"


rule fit_flow:
    input:
        statics=TABLES + "/statics.csv",
        flow_mean=TABLES + "/flow_mean.csv",
    output:
        hb=report(TABLES + "/fits_hb.csv", caption="../report/fits_hb.rst", category="Fits"),
        master=report(
            TABLES + "/fits_master.csv", caption="../report/fits_master.rst", category="Fits"
        ),
    log:
        LOGS + "/tables/fits_flow.log",
    script:
        "../scripts/fit_flow.py"
