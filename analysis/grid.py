"""The campaign's grid: how its axes are spelled, which runs it holds, where each result lives.

The workflow's rules, the cost model and the benchmarks all name runs by (law, near-field
model, phi, rate, seed), one folder level per axis (Snakemake's Paramspace layout,
docs/campaign.md). This module is the one place for the spelling of a number in a path
(:func:`path_number`), the near-field names (``none``, ``ehd``, ``mu<mu>``), the flow curves
of a config and their rates, the conversion of a rate between its two units, and the path
patterns under ``results/<campaign>``. It imports nothing heavy (the Snakefile imports it at
every start).
"""

from __future__ import annotations

from collections.abc import Mapping
from itertools import product
from typing import Any

#: Path patterns under ``results/<campaign>``; fields in braces, numbers by path_number.
PACKING_LS = "packings/seed~{seed}/ls.data"
PACKING = "packings/law~{law}/seed~{seed}/phi~{phi}/packing.data"
STATICS_DIR = "statics/law~{law}/phi~{phi}/seed~{seed}"
MODULUS = "statics/law~{law}/phi~{phi}/modulus.json"
QS_DIR = "quasistatic/law~{law}/phi~{phi}/seed~{seed}"


def run_dir(rate_units: str) -> str:
    """The path pattern of a shear run's folder, its rate folder named after its units."""
    return (f"shear/law~{{law}}/nearfield~{{nearfield}}/phi~{{phi}}/rate_{rate_units}~{{rate}}"
            "/seed~{seed}")


def path_number(x: float | str) -> str:
    """The one spelling of a number in paths and wildcards: 0.8 and 0.80 -> '0.8'."""
    return format(float(x), ".6g")


def path(pattern: str, **fields: Any) -> str:
    """``pattern`` filled in, numbers (phi, rate) spelled by :func:`path_number`."""
    return pattern.format(**{key: path_number(value) if isinstance(value, float) else value
                             for key, value in fields.items()})


def mu_name(mu: float | str) -> str:
    """The near-field name of sliding friction ``mu``: ``mu0.1``."""
    return f"mu{path_number(mu)}"


def flow_curves(config: Mapping[str, Any]) -> list[tuple[str, str, str]]:
    """(law, nearfield, phi) of every flow curve of a config, spelled as in the paths: the
    plain curves of each law and phi, then the near-field series (``ehd``, ``mu<mu>``)."""
    curves = [(law, "none", path_number(phi))
              for law, phi in product(config["laws"], sorted(config["phi"]))]
    nf = config["nearfield"]
    curves += [(nf["law"], "ehd", path_number(phi)) for phi in nf["ehd_phi"]]
    curves += [(nf["law"], mu_name(mu), path_number(phi))
               for mu, phi in product(nf["mu"], nf["mu_phi"])]
    return curves


def curve_rates(config: Mapping[str, Any], law: str, nearfield: str = "none") -> list[str]:
    """The rates of a flow curve, highest first, spelled as in the paths (with chain_rates
    each starts from the one before); a near-field series stops at nearfield.lowest_rate (it
    runs forward Euler, whose cost per strain unit grows as 1 / rate)."""
    shear = config["shear"]
    rates = shear.get("law_rates", {}).get(law, shear["rates"])
    if nearfield != "none":
        lowest = config["nearfield"].get("lowest_rate", 0.0)
        rates = [r for r in rates if r >= lowest * (1 - 1e-9)]
    return [path_number(r) for r in sorted(rates, reverse=True)]


def flow_runs(config: Mapping[str, Any]) -> list[dict[str, str]]:
    """Every shear run of a config as its wildcards: law, nearfield, phi, rate, seed."""
    return [
        {"law": law, "nearfield": nearfield, "phi": phi, "rate": rate, "seed": str(seed)}
        for law, nearfield, phi in flow_curves(config)
        for rate in curve_rates(config, law, nearfield)
        for seed in config["seeds"]
    ]


def rate_estar(rate: float, modulus: float, rate_units: str) -> float:
    """A rate given in ``rate_units`` (``G``: eta_s gdot / G; ``Estar``: eta_s gdot / E*)
    in units of E*, the unit LAMMPS runs in."""
    return float(rate) * float(modulus) if rate_units == "G" else float(rate)


def rate_g(rate: float, modulus: float, rate_units: str) -> float:
    """A rate given in ``rate_units`` in units of G, eta_s gdot / G."""
    return float(rate) if rate_units == "G" else float(rate) / float(modulus)
