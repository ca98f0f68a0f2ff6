"""A shear run that blows up fails alone, with its name and cause; the fix reruns the rest.

A time step far too large cannot be configured: the schema bounds `dt_safety` by 1
(and fix spg/overdamped its `safety`). The test lifts that one bound in a scratch copy
of the workflow and asks for 50 times the stability limit of the contacts. Both shear
runs (phi = 0.75, 0.85) blow up within a few steps; the statics of both phi, which do
not depend on them, must finish (`keep-going` of profiles/default), and nothing of a
failed run may look complete. After the config is fixed, a rerun makes only the shear
runs and what depends on them.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
import yaml
from cluster_runner import REPO, TABLES, load_config, snakemake, table_targets, write_config

pytestmark = [pytest.mark.workflow, pytest.mark.slow]

CAUSE = r"ERROR: Fix halt condition for fix-id (atoms_lost|stress_not_finite|time_step_unstable)"


def scratch_workflow(target: Path) -> Path:
    """The workflow with the schema's upper bound on dt_safety lifted to 100."""
    for name in ("workflow", "lammps_inputs", "config", "profiles"):
        shutil.copytree(REPO / name, target / name)
    shutil.copy(REPO / "Snakefile", target / "Snakefile")
    schema_path = target / "workflow" / "schemas" / "config.schema.yaml"
    schema = yaml.safe_load(schema_path.read_text())
    schema["properties"]["shear"]["properties"]["dt_safety"]["maximum"] = 100.0
    schema_path.write_text(yaml.safe_dump(schema))
    return target / "Snakefile"


def failure_config(dt_safety: float) -> dict:
    config = load_config()
    config.update(campaign="failure", phi=[0.75, 0.85])
    config["shear"].update(
        rates=[1.0e-4], chain_rates=False, strain_max=1, strain_window=0.5,
        strain_step_max=0.1, dt_safety=dt_safety,
    )
    return config


def test_blow_up_fails_alone_and_the_fix_runs_only_what_is_missing(tmp_path: Path):
    snakefile = scratch_workflow(tmp_path / "repo")
    workdir = tmp_path / "work"
    workdir.mkdir()
    tables = workdir / "results" / "failure" / "tables"
    targets = table_targets("failure")

    bad = write_config(tmp_path / "bad.yaml", failure_config(dt_safety=50.0))
    result = snakemake(
        *targets, "--cores", "2", "--configfile", str(bad), cwd=workdir, snakefile=snakefile
    )
    output = result.stdout
    assert result.returncode != 0
    for phi in ("0.75", "0.85"):
        assert re.search(
            rf"shear run law=power1\.5 nearfield=none phi={phi} rate=0\.0001 seed=1 failed "
            rf"\(exit status \d+\): {CAUSE} met on step \d+",
            output,
        ), output[-5000:]
        run = workdir / "results" / "failure" / "shear" / "law~power1.5" / "nearfield~none"
        run = run / f"phi~{phi}" / "rate_G~0.0001" / "seed~1"
        for name in ("final.data", "stress.h5"):
            assert not (run / name).exists(), name
    # the statics and quasi-static runs did not wait for the failed runs, the flow tables
    # were not made
    unaffected = {"statics", "fits_statics", "quasistatic", "quasistatic_mean"}
    for name in unaffected:
        assert (tables / f"{name}.csv").exists(), name
    for name in set(TABLES) - unaffected:
        assert not (tables / f"{name}.csv").exists(), name
    done = {path: path.stat().st_mtime_ns for path in workdir.rglob("*") if path.is_file()}

    fixed = write_config(tmp_path / "fixed.yaml", failure_config(dt_safety=0.5))
    result = snakemake(
        *targets, "--cores", "2", "--configfile", str(fixed), cwd=workdir, snakefile=snakefile
    )
    assert result.returncode == 0, result.stdout[-5000:]
    stats = result.stdout.split("Job stats:")[1].split("\n\n")[0]
    counts = dict(re.findall(r"^(\w+)\s+(\d+)$", stats, re.M))
    assert counts == {
        "shear": "2", "aggregate_flow": "1", "fit_flow": "1", "total": "4",
    }, stats
    for path, mtime in done.items():  # packings, statics and their tables stay as they were
        if "results" in path.parts and "shear" not in path.parts:
            assert path.stat().st_mtime_ns == mtime, f"{path} was made again"
    for name in TABLES:
        assert (tables / f"{name}.csv").exists(), name
