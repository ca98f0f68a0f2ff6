# Stage 6: fits with 95% confidence intervals: statics power laws in phi,
# Herschel-Bulkley flow curves, master curves.


rule fit_statics:
    input:
        statics=f"{TABLES}/statics.csv",
    output:
        fits=report(
            f"{TABLES}/fits_statics.csv",
            caption="../report/fits_statics.rst",
            category="Fits",
        ),
    log:
        logged(f"{TABLES}/fits_statics.log"),
    script:
        "../scripts/fit_statics.py"


rule fit_flow:
    input:
        statics=f"{TABLES}/statics.csv",
        flow_mean=f"{TABLES}/flow_mean.csv",
        quasistatic_mean=f"{TABLES}/quasistatic_mean.csv",
    output:
        hb=report(
            f"{TABLES}/fits_hb.csv", caption="../report/fits_hb.rst", category="Fits"
        ),
        master=report(
            f"{TABLES}/fits_master.csv",
            caption="../report/fits_master.rst",
            category="Fits",
        ),
    log:
        logged(f"{TABLES}/fits_flow.log"),
    params:
        rate_G_max=config["fits"]["hb_rate_G_max"],
        nearfield_rate_G_max=config["fits"]["nearfield_rate_G_max"],
    script:
        "../scripts/fit_flow.py"
