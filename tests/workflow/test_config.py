"""Shipped configs dry-run to the full job list; bad configs stop Snakemake at once."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import pytest
from snakemake_runner import REPO, TINY, load_config, snakemake, write_config

SHIPPED = [REPO / "config" / "config.yaml", REPO / "config" / "paper.yaml", TINY]


def job_counts(output: str) -> dict[str, int]:
    """The 'Job stats' table of a dry run, rule -> count."""
    table = output.split("Job stats:")[1]
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M)}


def expected_shear_runs(config: dict) -> int:
    """Shear runs of a config, counted from its grid independently of the workflow."""

    def n_rates(law: str) -> int:
        return len(config["shear"].get("law_rates", {}).get(law, config["shear"]["rates"]))

    nf = config["nearfield"]
    runs = sum(n_rates(law) * len(config["phi"]) for law in config["laws"])
    runs += n_rates(nf["law"]) * (len(nf["ehd_phi"]) + len(nf["mu"]) * len(nf["mu_phi"]))
    return runs * len(config["seeds"])


def test_lint_is_clean():
    result = snakemake("--lint", cwd=REPO)
    assert result.returncode == 0, result.stderr
    assert "Congratulations, your workflow is in a good condition" in result.stdout + result.stderr


@pytest.mark.parametrize("configfile", SHIPPED, ids=lambda p: p.name)
def test_dry_run_lists_every_job(configfile: Path, tmp_path: Path):
    result = snakemake(
        "--dry-run", "--quiet", "rules", "--configfile", str(configfile), cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    counts = job_counts(result.stdout + result.stderr)
    config = load_config(configfile)
    n_seeds, n_laws, n_phi = len(config["seeds"]), len(config["laws"]), len(config["phi"])
    assert counts["shear"] == expected_shear_runs(config)
    assert "timeseries" not in counts  # each LAMMPS job writes its own HDF5 file
    assert counts["quasistatic"] == n_seeds * n_laws * n_phi
    assert counts["packing"] == n_seeds
    assert counts["compress"] == n_seeds * n_laws
    assert counts["statics"] == n_seeds * n_laws * n_phi
    assert counts["modulus"] == n_laws * n_phi
    assert counts["figure"] == 7
    for rule in ("aggregate_statics", "aggregate_quasistatic", "aggregate_flow", "fit_statics",
                 "fit_flow", "all"):
        assert counts[rule] == 1


def _drop(config: dict, key: str) -> dict:
    del config[key]
    return config


def _set(section: str, **values) -> Callable[[dict], dict]:
    def change(config: dict) -> dict:
        return {**config, section: {**config[section], **values}}

    return change


BAD = {
    "phi_above_range": (lambda c: {**c, "phi": [0.75, 1.2]}, ["phi", "1.2", "maximum of 0.95"]),
    "unknown_law": (
        lambda c: {**c, "laws": ["power1.5", "power7"]},
        ["laws", "'power7' is not one of", "power1.5", "piecewise"],
    ),
    "negative_rate": (
        lambda c: {**c, "shear": {**c["shear"], "rates": [1e-3, -1e-4]}},
        ["rates", "-0.0001", "less than or equal to the minimum of 0.0"],
    ),
    "missing_key": (lambda c: _drop(c, "seeds"), ["'seeds' is a required property"]),
    "campaign_escapes_results": (
        lambda c: {**c, "campaign": "../../etc"},
        ["campaign", "does not match"],
    ),
    "campaign_injects_shell": (
        lambda c: {**c, "campaign": "x; rm -rf ~"},
        ["campaign", "does not match"],
    ),
    "strain_step_zero": (_set("quasistatic", dgamma=0.0),
                         ["dgamma", "less than or equal to the minimum of 0.0"]),
    "strain_step_too_large": (_set("quasistatic", dgamma=0.05),
                              ["dgamma", "0.05", "greater than or equal to the maximum of 0.05"]),
    "precision_zero": (_set("shear", precision=0.0),
                       ["precision", "less than or equal to the minimum of 0.0"]),
    "steady_window_above_strain_max": (
        _set("quasistatic", strain_steady_min=5.0, strain_max=1.0),
        ["quasistatic.strain_steady_min", "must not exceed", "quasistatic.strain_max"],
    ),
    "transient_and_window_above_strain_max": (
        _set("shear", strain_transient_min=1.8, strain_steady_min=0.5),
        ["shear.strain_transient_min", "shear.strain_steady_min", "shear.strain_max"],
    ),
    "unknown_relaxation": (_set("quasistatic", relax="bfgs"),
                           ["relax", "'bfgs' is not one of", "fire", "cg", "overdamped"]),
    "unknown_integrator": (_set("shear", integrator="rk4"),
                           ["integrator", "'rk4' is not one of", "euler", "implicit"]),
    "law_integrator_for_a_law_not_run": (
        _set("shear", law_integrator={"power3": "implicit"}),
        ["shear.law_integrator", "power3", "not in 'laws'"],
    ),
    "implicit_step_too_large": (_set("shear", dt_implicit=50),
                                ["dt_implicit", "50", "greater than the maximum of 10.0"]),
    "nearfield_phi_not_in_phi": (
        lambda c: {**c, "nearfield": {**c["nearfield"], "ehd_phi": [0.80]}},
        ["nearfield.ehd_phi", "0.8", "not in 'phi'"],
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_config_fails_fast_and_names_the_key(case: str, tiny_config: dict, tmp_path: Path):
    make_bad, messages = BAD[case]
    # results already there must survive the failed start untouched
    done = tmp_path / "results" / "tiny" / "tables" / "statics.csv"
    done.parent.mkdir(parents=True)
    done.write_text("law,phi\npower1.5,0.8\n")
    before = done.stat().st_mtime_ns
    configfile = write_config(tmp_path / "bad.yaml", make_bad(tiny_config))
    result = snakemake("--cores", "1", "--configfile", str(configfile), cwd=tmp_path, timeout=60)
    output = result.stdout + result.stderr
    assert result.returncode != 0
    for message in messages:
        assert message in output, output
    assert "Building DAG of jobs" not in output
    assert done.stat().st_mtime_ns == before
    assert done.read_text() == "law,phi\npower1.5,0.8\n"
