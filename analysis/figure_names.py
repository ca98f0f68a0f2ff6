"""The figures of the paper that the campaign makes, by name.

The one list the workflow (one ``figure`` job per name, ``workflow/rules/figures.smk``), the
plots (:data:`analysis.plots.FIGURES` maps each name to its function) and the tests share. It
lives apart from :mod:`analysis.plots` so that the Snakefile need not import matplotlib.
"""

FIGURE_NAMES: tuple[str, ...] = (
    "fig2_modulus",
    "fig3_contacts",
    "fig4_nearfield",
    "fig5_flow_curves",
    "fig6_master_curves",
    "fig7_alt_scaling",
    "figS2_yield_stress",
)
