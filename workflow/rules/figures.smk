# Stage 6: the figures of the paper, as PNG and PDF, with report captions.


rule figure:
    input:
        statics=TABLES + "/statics.csv",
        flow_mean=TABLES + "/flow_mean.csv",
        fits_statics=TABLES + "/fits_statics.csv",
        fits_hb=TABLES + "/fits_hb.csv",
        fits_master=TABLES + "/fits_master.csv",
    output:
        png=report(
            FIGURES + "/{figure}.png", caption="../report/{figure}.rst", category="Figures"
        ),
        pdf=FIGURES + "/{figure}.pdf",
    log:
        LOGS + "/figures/{figure}.log",
    wildcard_constraints:
        figure="|".join(FIGURE_NAMES),
    script:
        "../scripts/figure.py"
