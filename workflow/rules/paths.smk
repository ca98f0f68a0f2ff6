# Path patterns (Paramspace style: one folder level per grid axis, analysis/grid.py) and
# the targets built from them.
from itertools import product

from analysis import grid
from analysis.figure_names import FIGURE_NAMES


def results_path(path):
    """A path under the campaign's results."""
    return f"{RESULTS}/{path}"


def logged(path):
    """The log (or benchmark) path mirroring a results path."""
    return path.replace(RESULTS, LOGS, 1)


def benched(path):
    return path.replace(RESULTS, BENCH, 1)


PACKING_LS = results_path(grid.PACKING_LS)
PACKING = results_path(grid.PACKING)
STATICS_DIR = results_path(grid.STATICS_DIR)
MODULUS = results_path(grid.MODULUS)
QS_DIR = results_path(grid.QS_DIR)
RUN_DIR = results_path(grid.run_dir(RATE_UNITS))
TABLES = results_path("tables")
FIGURES = results_path("figures")



def statics_points():
    return [
        dict(law=law, phi=phi, seed=seed)
        for law, phi, seed in product(LAWS, PHIS, SEEDS)
    ]


def all_quasistatic_files(name):
    return [f"{QS_DIR.format(**point)}/{name}" for point in statics_points()]


def all_tables():
    names = [
        "statics", "quasistatic", "quasistatic_mean", "flow", "flow_mean",
        "fits_statics", "fits_hb", "fits_master",
    ]
    return [f"{TABLES}/{name}.csv" for name in names]


def all_figures():
    return [
        f"{FIGURES}/{name}.{ext}" for name in FIGURE_NAMES for ext in ("png", "pdf")
    ]


def all_moduli():
    return [MODULUS.format(law=law, phi=phi) for law, phi in product(LAWS, PHIS)]


def all_run_files(name):
    return [f"{RUN_DIR.format(**run)}/{name}" for run in grid.flow_runs(config)]
