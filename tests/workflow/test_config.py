"""Shipped configs dry-run to the full job list; bad configs stop Snakemake at once."""

from __future__ import annotations

import copy
import re
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml
from snakemake.utils import validate
from snakemake_runner import REPO, TINY, load_config, snakemake, write_config

from analysis.lammps_plugin import open_lammps

DEFAULT = REPO / "config" / "config.yaml"
PAPER = REPO / "config" / "paper.yaml"
SHIPPED = [DEFAULT, PAPER, TINY, REPO / "config" / "smoke.yaml"]
SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"


def job_counts(output: str) -> dict[str, int]:
    """The 'Job stats' table of a dry run, rule -> count."""
    table = output.split("Job stats:")[1]
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M)}


def expected_shear_runs(config: dict) -> int:
    """Shear runs of a config, counted from its grid independently of the workflow."""

    def n_rates(law: str, lowest: float = 0.0) -> int:
        rates = config["shear"].get("law_rates", {}).get(law, config["shear"]["rates"])
        return sum(rate >= lowest for rate in rates)

    nf = config["nearfield"]
    runs = sum(n_rates(law) * len(config["phi"]) for law in config["laws"])
    # the near-field series stop at nearfield.lowest_rate (schema default 1e-5)
    runs += n_rates(nf["law"], nf.get("lowest_rate", 1e-5)) * (
        len(nf["ehd_phi"]) + len(nf["mu"]) * len(nf["mu_phi"]))
    return runs * len(config["seeds"])


#: The one lint the workflow keeps: its rules name no conda environment, because every job
#: runs in the environment of the Python that runs Snakemake (the launcher is that Python, and
#: the plugin is built against its LAMMPS), which `make setup` makes from pyproject.toml.
CONDA_LINT = "* Specify a conda environment or container for each rule."


def test_lint_is_clean():
    result = snakemake("--lint", cwd=REPO)
    output = result.stdout + result.stderr
    lints = [line.strip() for line in output.splitlines() if line.strip().startswith("* ")]
    assert lints, output  # the lint ran
    assert set(lints) == {CONDA_LINT + ":"}, output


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
    assert counts["compress"] == n_seeds * n_laws * n_phi  # one job per phi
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
        lambda c: {**c, "laws": ["power1.5", "hooke"]},
        ["laws", "'hooke' does not match", "piecewise", "n > 1"],
    ),
    "power_law_the_plugin_refuses": (  # pair_style spg: n must be > 1
        lambda c: {**c, "laws": ["power1.5", "power1"]},
        ["laws", "'power1' does not match", "n > 1"],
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


# --------------------------------------------------------------------------------------------
# The force laws: any power law the plugin computes
# --------------------------------------------------------------------------------------------


def _validated(config: dict, schema: Path = SCHEMA) -> dict:
    """``config`` (a copy) validated by Snakemake's validate, which fills the schema's defaults."""
    config = copy.deepcopy(config)
    validate(config, str(schema))
    return config


def test_any_power_law_the_plugin_computes_runs(tiny_config: dict, tmp_path: Path):
    """power2 (like any n > 1) passes the schema and plans its jobs, with a rate list of its own."""
    config = {**tiny_config, "laws": ["power1.5", "power2", "piecewise"]}
    config["shear"] = {**config["shear"], "law_rates": {"power2": [1.0e-2]}}
    configfile = write_config(tmp_path / "power2.yaml", config)
    result = snakemake("--dry-run", "--quiet", "rules", "--configfile", str(configfile),
                       cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    counts = job_counts(result.stdout + result.stderr)
    assert counts["shear"] == expected_shear_runs(load_config(configfile))


#: Spellings of laws: accepted by the schema (True) or refused (False). Every accepted power
#: law is one the plugin computes; every exponent the plugin refuses (n <= 1) is refused.
LAW_NAMES = {
    "power1.5": True, "power2": True, "power2.5": True, "power3": True, "power5": True,
    "power10": True, "power1.01": True, "piecewise": True,
    "power1": False, "power1.0": False, "power0.5": False, "power0": False,
    # exponents the plugin accepts, refused as second spellings of an accepted name
    "power2.0": False, "power02": False, "power1e1": False,
    "power": False, "power-2": False, "hertz": False, "piecewise2": False,
}


def _plugin_accepts(law: str) -> bool:
    """Whether ``pair_style spg`` takes the law as the workflow passes it (params.smk,
    law_args: 'power2' -> 'power 2')."""
    words = "piecewise" if law == "piecewise" else f"power {law.removeprefix('power')}"
    lmp = open_lammps()
    try:
        lmp.commands_string("units lj\natom_style sphere\nregion box block 0 4 0 4 0 4\n"
                            f"create_box 1 box\npair_style spg {words}")
        return True
    except Exception as error:  # LAMMPS raises Exception with its ERROR message
        if "Pair spg" not in str(error):
            raise
        return False
    finally:
        lmp.close()


def _exponent(law: str) -> float | None:
    """The number after 'power', if it is one."""
    try:
        return float(law.removeprefix("power")) if law.startswith("power") else None
    except ValueError:
        return None


@pytest.mark.parametrize("law", sorted(LAW_NAMES))
def test_schema_laws_are_the_plugins(law: str, tiny_config: dict):
    config = {**tiny_config, "laws": [law],
              "nearfield": {**tiny_config["nearfield"], "law": law}}
    config["shear"] = {**config["shear"], "law_integrator": {}}
    try:
        _validated(config)
        accepted = True
    except Exception as error:  # snakemake's WorkflowError, naming the field and the value
        assert "['laws']" in str(error) and repr(law) in str(error), error
        accepted = False
    assert accepted == LAW_NAMES[law]
    if accepted:
        assert _plugin_accepts(law)  # the schema accepts only laws the plugin computes
    elif _exponent(law) is not None and _exponent(law) <= 1.0:
        assert not _plugin_accepts(law)  # and refuses every exponent the plugin refuses


# --------------------------------------------------------------------------------------------
# One set of defaults: the schema's are the default campaign's
# --------------------------------------------------------------------------------------------

#: Optional keys whose schema default is knowingly not the default campaign's value (none
#: now: the default campaign runs every law at the same rates, law_rates' default {}).
KNOWN_DEPARTURES: set[str] = set()


def _without_defaults(config: dict, schema: dict) -> dict:
    """``config`` without its optional keys that have a schema default, in nested sections too."""
    properties, required = schema.get("properties", {}), set(schema.get("required", []))
    kept = {}
    for key, value in config.items():
        sub = properties.get(key, {})
        if "default" in sub and key not in required:
            continue
        if isinstance(value, dict) and "properties" in sub:
            value = _without_defaults(value, sub)
        kept[key] = value
    return kept


def _required_defaults(config: dict, schema: dict, where: str = "") -> dict[str, tuple]:
    """Dotted key -> (schema default, config value) of the required keys that have a default
    (jsonschema checks 'required' before it fills defaults: they document the default only)."""
    found = {}
    for key, sub in schema.get("properties", {}).items():
        if key not in config:
            continue
        if "default" in sub and key in schema.get("required", []):
            found[where + key] = (sub["default"], config[key])
        if isinstance(config[key], dict) and "properties" in sub:
            found.update(_required_defaults(config[key], sub, f"{where}{key}."))
    return found


def _differences(a: object, b: object, where: str = "") -> list[str]:
    """Dotted keys (top level or one section deep) where the configs ``a`` and ``b`` differ."""
    if isinstance(a, dict) and isinstance(b, dict) and where.count(".") < 2:
        return [found for key in sorted(set(a) | set(b), key=str)
                for found in _differences(a.get(key), b.get(key), f"{where}{key}.")]
    return [] if a == b else [where.rstrip(".")]


def default_departures(config: dict, schema_path: Path = SCHEMA) -> list[str]:
    """Dotted keys whose schema default is not ``config``'s value: the config without its
    defaulted keys, validated (defaults filled), against the whole config validated."""
    schema = yaml.safe_load(schema_path.read_text())
    filled = _validated(_without_defaults(config, schema), schema_path)
    departures = _differences(filled, _validated(config, schema_path))
    departures += [key for key, (default, value) in
                   _required_defaults(config, schema).items() if default != value]
    return sorted(departures)


def test_schema_defaults_are_the_default_campaigns():
    config = load_config(DEFAULT)
    schema = yaml.safe_load(SCHEMA.read_text())
    stripped = _without_defaults(config, schema)
    assert "rattler_contacts" not in stripped["statics"] and "fits" in stripped  # it strips
    assert default_departures(config) == sorted(KNOWN_DEPARTURES)


@pytest.mark.parametrize(("section", "key", "value"), [
    ("shear", "precision", 0.02),  # an optional key
    ("statics", "rattler_contacts", 5),
    ("fits", "hb_rate_G_max", None),
    ("ordering", "threshold", 0.1),  # a required key with a default
])
def test_a_default_that_differs_is_found(tmp_path: Path, section: str, key: str, value):
    schema = yaml.safe_load(SCHEMA.read_text())
    schema["properties"][section]["properties"][key]["default"] = value
    changed = tmp_path / "config.schema.yaml"
    changed.write_text(yaml.safe_dump(schema, sort_keys=False))
    found = default_departures(load_config(DEFAULT), changed)
    assert found == sorted(KNOWN_DEPARTURES | {f"{section}.{key}"})


def _line_comments(path: Path) -> dict[str, str]:
    """Dotted key (top level or one section deep) -> the comment on the line that sets it."""
    comments, section = {}, ""
    for line in path.read_text().splitlines():
        match = re.match(r"^( *)([A-Za-z_]\w*):(.*)$", line)
        if not match or len(match.group(1)) > 2:
            continue
        indent, key, rest = match.groups()
        section = key if not indent else section
        comments[f"{section}.{key}" if indent else key] = rest.partition("#")[2]
    return comments


def test_paper_config_says_where_it_departs_from_the_defaults():
    departs = _differences(_validated(load_config(PAPER)), _validated(load_config(DEFAULT)))
    comments = _line_comments(PAPER)
    assert "shear.precision" in departs and "packing.dphi" in departs
    unmarked = [key for key in departs if key != "campaign" and "default" not in comments[key]]
    assert not unmarked, f"config/paper.yaml departs from the defaults unmarked: {unmarked}"
    marked = [key for key, comment in comments.items()
              if re.search(r"\bdefault\b", comment) and key not in departs]
    assert not marked, f"config/paper.yaml marks values equal to the defaults: {marked}"
