"""config/smoke.yaml: valid, the suite's tiny campaign under its own name, departures marked."""

from __future__ import annotations

import re

from snakemake.utils import validate
from snakemake_runner import REPO, TINY, load_config

SMOKE = REPO / "config" / "smoke.yaml"
DEFAULT = REPO / "config" / "config.yaml"
SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"


def test_smoke_config_is_valid_and_is_the_tiny_campaign():
    """The test suite runs the tiny campaign end to end, so the smoke campaign is tested."""
    smoke = load_config(SMOKE)
    validate(smoke, str(SCHEMA))
    assert smoke["campaign"] == "smoke"
    assert load_config(SMOKE) == {**load_config(TINY), "campaign": "smoke"}


def test_smoke_config_marks_where_it_departs_from_the_default():
    smoke, default = load_config(SMOKE), load_config(DEFAULT)
    departs = set()
    for key, value in smoke.items():
        if isinstance(value, dict):
            departs |= {f"{key}.{k}" for k, v in value.items() if default[key].get(k) != v}
        elif default.get(key) != value:
            departs.add(key)
    comments, section = {}, ""
    for line in SMOKE.read_text().splitlines():
        match = re.match(r"^( *)([A-Za-z_]\w*):(.*)$", line)
        if match and len(match.group(1)) <= 2:
            indent, key, rest = match.groups()
            section = key if not indent else section
            comments[f"{section}.{key}" if indent else key] = rest.partition("#")[2]
    assert {"n_particles", "laws", "shear.rates", "fits.hb_rate_G_max"} <= departs
    unmarked = sorted(key for key in departs - {"campaign"}
                      if not re.search(r"\bdefault\b", comments[key]))
    assert not unmarked, f"config/smoke.yaml departs from the defaults unmarked: {unmarked}"
    marked = sorted(key for key, comment in comments.items()
                    if re.search(r"\bdefault\b", comment) and key not in departs)
    assert not marked, f"config/smoke.yaml marks values equal to the defaults: {marked}"
