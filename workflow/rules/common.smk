# Shared helpers: the grid of the campaign, path patterns, input functions.
import json
import shutil
import sys
from itertools import product
from pathlib import Path


def fmt(x):
    """The one spelling of a number in paths and wildcards: 0.8 and 0.80 -> '0.8'."""
    return format(float(x), ".6g")


def check_config(cfg):
    """Consistency checks the schema cannot express; fail before any job runs."""
    phis = {fmt(p) for p in cfg["phi"]}
    nf = cfg["nearfield"]
    if (nf["ehd_phi"] or nf["mu"]) and nf["law"] not in cfg["laws"]:
        raise ValueError(
            f"config key 'nearfield.law' = {nf['law']!r} must be one of 'laws' {cfg['laws']}"
        )
    for key in ("ehd_phi", "mu_phi"):
        extra = sorted({fmt(p) for p in nf[key]} - phis)
        if extra:
            raise ValueError(
                f"config key 'nearfield.{key}' has phi {extra} not in 'phi' {sorted(phis)}"
            )
    sh = cfg["shear"]
    unknown = sorted(set(sh.get("law_rates", {})) - set(cfg["laws"]))
    if unknown:
        raise ValueError(
            f"config key 'shear.law_rates' names laws {unknown} not in 'laws' {cfg['laws']}"
        )
    if sh["strain_steady"] >= sh["strain_total"]:
        raise ValueError(
            f"config key 'shear.strain_steady' = {sh['strain_steady']} must be smaller than "
            f"'shear.strain_total' = {sh['strain_total']}"
        )


check_config(config)

# the LAMMPS launcher of the environment that runs snakemake (it finds the plugin)
_venv_lmp = Path(sys.executable).parent / "lmp"
LMP = str(_venv_lmp) if _venv_lmp.exists() else (shutil.which("lmp") or "lmp")

# inputs live in the repository, results in the working directory (--directory)
INPUTS = str(Path(workflow.basedir) / "lammps_inputs")

CAMPAIGN = config["campaign"]
RESULTS = f"results/{CAMPAIGN}"
LOGS = f"logs/{CAMPAIGN}"
BENCH = f"benchmarks/{CAMPAIGN}"
SHEAR = config["shear"]
RATE_UNITS = SHEAR["rate_units"]
PHIS = sorted(fmt(p) for p in config["phi"])
SEEDS = [str(s) for s in config["seeds"]]
LAWS = list(config["laws"])


def rates_for(law):
    """The rates of a law, highest first (with chain_rates each starts from the previous one)."""
    rates = SHEAR.get("law_rates", {}).get(law, SHEAR["rates"])
    return [fmt(r) for r in sorted(rates, reverse=True)]


wildcard_constraints:
    law=r"power[0-9.]+|piecewise",
    phi=r"[0-9.]+",
    seed=r"[0-9]+",
    rate=r"[0-9.e+-]+",
    nearfield=r"none|ehd|mu[0-9.e+-]+",


def law_args(law):
    """pair_style spg arguments of a law name: 'power1.5' -> 'power 1.5'."""
    return "piecewise" if law == "piecewise" else f"power {law.removeprefix('power')}"


def nearfield_args(nearfield):
    """pair_style spg keywords of a near-field model: 'ehd', 'mu0.1' or 'none'."""
    if nearfield == "none":
        return ""
    if nearfield == "ehd":
        return "ehd yes"
    return f"mu {nearfield.removeprefix('mu')}"


def law_phis(law):
    """The phi of every packing a law needs."""
    return PHIS


def flow_grid():
    """Every shear run as a dict of wildcards: the plain flow curves and the near-field series."""
    runs = [
        dict(law=law, nearfield="none", phi=phi) for law, phi in product(LAWS, PHIS)
    ]
    nf = config["nearfield"]
    runs += [dict(law=nf["law"], nearfield="ehd", phi=fmt(p)) for p in nf["ehd_phi"]]
    runs += [
        dict(law=nf["law"], nearfield=f"mu{fmt(mu)}", phi=fmt(p))
        for mu, p in product(nf["mu"], nf["mu_phi"])
    ]
    return [
        dict(run, rate=rate, seed=seed)
        for run in runs
        for rate in rates_for(run["law"])
        for seed in SEEDS
    ]


# ---- path patterns (Paramspace style: one folder level per grid axis)


def res(path):
    """A path under the campaign's results."""
    return f"{RESULTS}/{path}"


def logged(path):
    """The log (or benchmark) path mirroring a results path."""
    return path.replace(RESULTS, LOGS, 1)


def benched(path):
    return path.replace(RESULTS, BENCH, 1)


PACKING_LS = res("packings/seed~{seed}/ls.data")
PACKING = res("packings/law~{law}/seed~{seed}/phi~{phi}/packing.data")
STATICS_DIR = res("statics/law~{law}/phi~{phi}/seed~{seed}")
MODULUS = res("statics/law~{law}/phi~{phi}/modulus.json")
RUN_DIR = res(
    f"shear/law~{{law}}/nearfield~{{nearfield}}/phi~{{phi}}/rate_{RATE_UNITS}~{{rate}}/seed~{{seed}}"
)
TABLES = res("tables")
FIGURES = res("figures")

FIGURE_NAMES = [
    "fig2_modulus",
    "fig3_contacts",
    "fig4_nearfield",
    "fig5_flow_curves",
    "fig6_master_curves",
    "fig7_alt_scaling",
    "figS2_yield_stress",
]


def statics_points():
    return [
        dict(law=law, phi=phi, seed=seed)
        for law, phi, seed in product(LAWS, PHIS, SEEDS)
    ]


def all_tables():
    names = ["statics", "flow", "flow_mean", "fits_statics", "fits_hb", "fits_master"]
    return [f"{TABLES}/{name}.csv" for name in names]


def all_figures():
    return [
        f"{FIGURES}/{name}.{ext}" for name in FIGURE_NAMES for ext in ("png", "pdf")
    ]


# ---- input functions


def shear_start(wildcards):
    """The start configuration: the quiescent packing, or the end of the next higher rate."""
    rates = rates_for(wildcards.law)
    i = rates.index(wildcards.rate)
    if SHEAR.get("chain_rates", True) and i > 0:
        previous = RUN_DIR.format(**{**dict(wildcards), "rate": rates[i - 1]})
        return f"{previous}/final.data"
    return PACKING.format(law=wildcards.law, seed=wildcards.seed, phi=wildcards.phi)


def shear_inputs(wildcards):
    inputs = {"start": shear_start(wildcards)}
    if RATE_UNITS == "G":
        inputs["modulus"] = MODULUS.format(law=wildcards.law, phi=wildcards.phi)
    return inputs


def rate_estar(wildcards, input):
    """The applied rate eta_s*gdot/E* of a run (needs the modulus for rates in units of G)."""
    rate = float(wildcards.rate)
    if RATE_UNITS == "G":
        with open(input.modulus) as handle:
            rate *= json.load(handle)["G"]
    return format(rate, ".10g")


def law_params(wildcards):
    return law_args(wildcards.law)


def nearfield_params(wildcards):
    return nearfield_args(wildcards.nearfield)


def ghost_velocity(wildcards):
    """Ghost atoms carry velocities only for the near-field drag (it halves the comm cost)."""
    return "no" if wildcards.nearfield == "none" else "yes"


def statics_files(name):
    """Input function: the file ``name`` of the statics of every seed of a (law, phi)."""

    def files(wildcards):
        return [
            f"{STATICS_DIR.format(law=wildcards.law, phi=wildcards.phi, seed=seed)}/{name}"
            for seed in SEEDS
        ]

    return files


def shear_runtime(wildcards, attempt):
    """Minutes: measured cost ~ 2.6e-5/x s per strain unit per 1000 particles (MODEL.md)."""
    x = float(wildcards.rate) if RATE_UNITS == "G" else float(wildcards.rate) / 0.01
    seconds = (
        max(0.6, 2.6e-5 / x) * SHEAR["strain_total"] * config["n_particles"] / 1000
    )
    return int(10 + 3 * seconds / 60 * attempt)


def timeseries_params(wildcards):
    return {
        "law": wildcards.law,
        "nearfield": wildcards.nearfield,
        "phi": float(wildcards.phi),
        "rate": float(wildcards.rate),
        "rate_units": RATE_UNITS,
        "seed": int(wildcards.seed),
        "n_particles": config["n_particles"],
    }


def all_moduli():
    return [MODULUS.format(law=law, phi=phi) for law, phi in product(LAWS, PHIS)]


def all_run_files(name):
    return [f"{RUN_DIR.format(**run)}/{name}" for run in flow_grid()]
