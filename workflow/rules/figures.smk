# Stage 7: the figures of the paper, as PNG and PDF, with report captions.
from analysis.figure_names import FIGURE_NAMES


rule figure:
    input:
        statics=f"{TABLES}/statics.csv",
        flow_mean=f"{TABLES}/flow_mean.csv",
        fits_statics=f"{TABLES}/fits_statics.csv",
        fits_hb=f"{TABLES}/fits_hb.csv",
        fits_master=f"{TABLES}/fits_master.csv",
        quasistatic_mean=f"{TABLES}/quasistatic_mean.csv",
    output:
        png=report(
            f"{FIGURES}/{{figure}}.png",
            caption="../report/figure.rst",
            category="Figures",
        ),
        pdf=f"{FIGURES}/{{figure}}.pdf",
    log:
        logged(f"{FIGURES}/{{figure}}.log"),
    wildcard_constraints:
        figure="|".join(FIGURE_NAMES),
    script:
        "../scripts/figure.py"
