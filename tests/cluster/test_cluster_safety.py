"""Config values cannot reach a shell as commands, nor paths outside results/.

Every value of a config ends up in a shell command or a path: names in paths and
LAMMPS arguments, numbers in paths (phi~0.85) and on LAMMPS's command line. The schema
must therefore let through only enumerated names, names of a safe pattern, and numbers.
The structural tests walk the schema; the others feed hostile values for every leaf of
the tiny config to the JSON Schema validator that Snakemake's `validate` uses (in
process, all of them) and to real Snakemake runs (a few), which must stop before the
DAG and leave no trace.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from cluster_runner import REPO, snakemake, write_config
from jsonschema.validators import validator_for

pytestmark = pytest.mark.workflow

SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"
TINY = REPO / "tests" / "workflow" / "config_tiny.yaml"
SAFE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
HOSTILE = [
    "x; touch PWNED",
    "$(touch PWNED)",
    "`touch PWNED`",
    "x && touch PWNED",
    "x | touch PWNED",
    "x\ntouch PWNED",
    "' ; touch PWNED; '",
    "../../escape",
    "/tmp/escape",
    "a b",
    "",
]


def load(path: Path) -> dict:
    with open(path) as handle:
        return yaml.safe_load(handle)


def string_nodes(node: dict, where: str = "") -> Iterator[tuple[str, dict]]:
    """Every sub-schema that admits strings, with its location."""
    types = node.get("type")
    if types == "string" or (isinstance(types, list) and "string" in types):
        yield where, node
    for key, sub in node.get("properties", {}).items():
        yield from string_nodes(sub, f"{where}.{key}")
    for key, sub in node.get("patternProperties", {}).items():
        yield from string_nodes(sub, f"{where}[{key}]")
    if isinstance(node.get("items"), dict):
        yield from string_nodes(node["items"], f"{where}[]")


def test_every_string_of_the_schema_is_an_enum_or_a_safe_pattern():
    schema = load(SCHEMA)
    nodes = list(string_nodes(schema))
    assert nodes  # the walk found the strings
    for where, node in nodes:
        if "enum" in node:
            assert all(SAFE_NAME.match(value) for value in node["enum"]), where
        else:
            assert "pattern" in node, f"{where}: a free string could reach a shell"
            pattern = re.compile(node["pattern"])
            for value in HOSTILE:
                assert not pattern.search(value), f"{where} admits {value!r}"


def test_objects_admit_no_unknown_keys():
    def objects(node: dict, where: str = "") -> Iterator[tuple[str, dict]]:
        if node.get("type") == "object":
            yield where, node
        for key, sub in node.get("properties", {}).items():
            yield from objects(sub, f"{where}.{key}")
        for key, sub in node.get("patternProperties", {}).items():
            yield from objects(sub, f"{where}[{key}]")

    for where, node in objects(load(SCHEMA)):
        assert node.get("additionalProperties") is False, where
        for key in node.get("patternProperties", {}):
            for value in HOSTILE:
                assert not re.search(key, value), f"{where} admits the key {value!r}"


def leaves(node: object, path: tuple = ()) -> Iterator[tuple]:
    """The path of every scalar of a config."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield from leaves(value, (*path, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from leaves(value, (*path, i))
    else:
        yield path


def replaced(config: dict, path: tuple, value: object) -> dict:
    bad = copy.deepcopy(config)
    node = bad
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return bad


def test_validation_rejects_hostile_values_in_every_leaf():
    schema = load(SCHEMA)
    validator = validator_for(schema)(schema)

    def rejected(config: dict) -> bool:
        return not validator.is_valid(config)

    config = load(TINY)
    assert not rejected(config)  # the tiny config itself is valid
    paths = list(leaves(config))
    assert len(paths) > 30
    for path in paths:
        for value in HOSTILE:
            assert rejected(replaced(config, path, value)), (path, value)
    # a law with a hostile name as a key of law_rates
    for value in HOSTILE:
        bad = copy.deepcopy(config)
        bad["shear"]["law_rates"] = {value: [1.0e-3]}
        assert rejected(bad), value


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (("laws", 0), "power1.5; touch PWNED", "does not match"),
        (("nearfield", "law"), "$(touch PWNED)", "does not match"),
        (("phi", 0), "0.75 && touch PWNED", "is not of type 'number'"),
    ],
)
def test_snakemake_stops_before_the_dag(path, value, message, tmp_path: Path):
    configfile = write_config(tmp_path / "bad.yaml", replaced(load(TINY), path, value))
    result = snakemake("--cores", "1", "--configfile", str(configfile), cwd=tmp_path, timeout=60)
    assert result.returncode != 0
    assert message in result.stdout, result.stdout[-3000:]
    assert "Building DAG of jobs" not in result.stdout
    assert not list(tmp_path.rglob("PWNED")) and not (tmp_path / "results").exists()
