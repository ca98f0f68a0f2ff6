"""The tiny campaign end to end: real LAMMPS runs, real Snakemake, real HDF5 files."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from snakemake_runner import TINY, copy_project, load_config, snakemake, start_snakemake

from analysis import runtime
from analysis.figure_names import FIGURE_NAMES
from analysis.io import read_timeseries

pytestmark = [pytest.mark.workflow, pytest.mark.slow]

TABLES = [
    "statics", "quasistatic", "quasistatic_mean", "flow", "flow_mean", "fits_statics",
    "fits_hb", "fits_master",
]


SECOND: dict[str, subprocess.CompletedProcess] = {}


@pytest.fixture(scope="module")
def project(tmp_path_factory) -> Path:
    """The Snakefile of a copy of the project (workflow, input scripts, plugin sources) that
    the tests below may edit; the campaign runs from it."""
    return copy_project(tmp_path_factory.mktemp("project"))


@pytest.fixture(scope="module")
def campaign(project: Path, tmp_path_factory) -> Path:
    """Working directory of one complete run of the tiny campaign; while it ran, a second
    Snakemake was started on the same directory (its result in SECOND["run"])."""
    workdir = tmp_path_factory.mktemp("tiny")
    args = ["--cores", "2", "--configfile", str(TINY)]
    with open(workdir / "first.out", "w") as out:
        first = start_snakemake(*args, cwd=workdir, stdout=out, snakefile=project)
        deadline = time.monotonic() + 300
        while not list((workdir / "results").rglob("*.data")) and time.monotonic() < deadline:
            assert first.poll() is None, (workdir / "first.out").read_text()[-3000:]
            time.sleep(0.2)
        SECOND["run"] = snakemake(*args, cwd=workdir, timeout=300, snakefile=project)
        first.wait(timeout=900)
    assert first.returncode == 0, (workdir / "first.out").read_text()[-3000:]
    return workdir


def test_second_workflow_on_the_same_campaign_is_refused(campaign: Path):
    """Snakemake's lock: the second one stops at once, the first finished unharmed (its
    tables are checked by the tests below)."""
    second = SECOND["run"]
    assert second.returncode != 0
    assert "Directory cannot be locked" in second.stdout + second.stderr
    assert "LockException" in second.stdout + second.stderr


def test_every_table_and_figure_is_made(campaign: Path):
    results = campaign / "results" / "tiny"
    for name in TABLES:
        assert len(pd.read_csv(results / "tables" / f"{name}.csv")) > 0, name
    config = load_config(TINY)
    # the quasi-static yield stress anchors an HB fit of every curve without Coulomb
    # friction, and a master curve of every law
    hb = pd.read_csv(results / "tables" / "fits_hb.csv")
    held = hb[(hb["yield_source"] == "quasistatic") & (hb["quantity"] == "sigma")]
    assert set(zip(held["law"], held["phi"].round(6), strict=True)) >= {
        (law, round(phi, 6)) for law in config["laws"] for phi in config["phi"]
    }
    assert set(hb.loc[hb["nearfield"] == "mu", "yield_source"]) == {"free"}
    master = pd.read_csv(results / "tables" / "fits_master.csv")
    assert {"law", "scaling", "quantity", "yield", "k", "m", "k_lo", "k_hi",
            "yield_source"} <= set(master)
    assert set(master["law"]) == set(config["laws"])
    for name in FIGURE_NAMES:
        for ext in ("png", "pdf"):
            assert (results / "figures" / f"{name}.{ext}").stat().st_size > 1000


def test_second_run_has_nothing_to_do(project: Path, campaign: Path):
    result = snakemake("--cores", "2", "--configfile", str(TINY), cwd=campaign,
                       snakefile=project)
    assert result.returncode == 0, result.stderr
    assert "Nothing to be done" in result.stdout + result.stderr


def _planned_rules(project: Path, campaign: Path, configfile: Path = TINY) -> dict[str, int]:
    """The jobs per rule that a dry run with ``configfile`` would run."""
    result = snakemake("-n", "--configfile", str(configfile), cwd=campaign, snakefile=project)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    out = result.stdout + result.stderr
    if "Nothing to be done" in out:
        return {}
    table = out.split("Job stats:", 1)[1].split("total", 1)[0]
    rows = (line.split() for line in table.splitlines()[3:] if line.strip())
    return {name: int(count) for name, count in rows}


@pytest.mark.parametrize("edit, expected", [
    # a comment, and a key that changes neither a result nor how it is cut
    (lambda text: text + "\n# a comment no rule reads\n", {}),
    (lambda text: re.sub(r"time_limit_factor: \S+", "time_limit_factor: 5", text), {}),
    # a key only the fits read: the fits and what follows them
    (lambda text: re.sub(r"hb_rate_G_max: \S+", "hb_rate_G_max: 0.02", text),
     {"fit_flow": 1, "figure": 7, "all": 1}),
    # a key only the aggregation of the flow runs reads: it, and what follows it
    (lambda text: re.sub(r"threshold: \S+", "threshold: 0.6", text),
     {"aggregate_flow": 1, "fit_flow": 1, "figure": 7, "all": 1}),
    # one more rate, below the others and below nearfield.lowest_rate: the runs of the 4
    # plain series x seeds (the near-field series stop at 1e-5), then the tables on
    (lambda text: text.replace("rates: [1.0e-1, 1.0e-2, 1.0e-3, 1.0e-4, 1.0e-5]",
                               "rates: [1.0e-1, 1.0e-2, 1.0e-3, 1.0e-4, 1.0e-5, 1.0e-6]"),
     {"shear": 8, "aggregate_flow": 1, "fit_flow": 1, "figure": 7, "all": 1}),
    # one more phi, above the others: its compressions (from the packings at 0.85; laws x
    # seeds), statics, moduli, quasi-static runs and the shear runs of the plain series
    # (laws x rates x seeds; the near-field series keep their own phi), then the tables on
    (lambda text: text.replace("phi: [0.75, 0.85]", "phi: [0.75, 0.85, 0.9]"),
     {"compress": 4, "statics": 4, "modulus": 2, "quasistatic": 4, "shear": 20,
      "aggregate_statics": 1, "aggregate_quasistatic": 1, "aggregate_flow": 1,
      "fit_statics": 1, "fit_flow": 1, "figure": 7, "all": 1}),
], ids=["comment", "time-limit", "fits-key", "ordering-key", "new-rate", "new-phi"])
def test_a_config_edit_reruns_only_the_stages_that_read_it(project: Path, campaign: Path,
                                                           tmp_path: Path, edit, expected):
    text = TINY.read_text()
    edited = edit(text)
    assert edited != text
    configfile = tmp_path / "edited.yaml"
    configfile.write_text(edited)
    assert _planned_rules(project, campaign, configfile) == expected


@contextmanager
def _edited(path: Path, edit: Callable[[str], str]) -> Iterator[None]:
    """``path`` edited for the duration of the block, then restored."""
    text = path.read_text()
    path.write_text(edit(text))
    try:
        yield
    finally:
        path.write_text(text)


#: every LAMMPS job of the tiny campaign and all that follows them (the packings' growth is
#: Python, not LAMMPS)
EVERY_LAMMPS_JOB = {
    "compress": 8, "statics": 8, "modulus": 4, "quasistatic": 8, "shear": 60,
    "aggregate_statics": 1, "aggregate_quasistatic": 1, "aggregate_flow": 1,
    "fit_statics": 1, "fit_flow": 1, "figure": 7, "all": 1,
}


@pytest.mark.parametrize("part, expected", [
    # read by the shear runs only: every shear run, then the flow tables on
    ("lammps_inputs/in.shear",
     {"shear": 60, "aggregate_flow": 1, "fit_flow": 1, "figure": 7, "all": 1}),
    # read by the quasi-static runs only: them, then their tables and what holds their yield
    ("lammps_inputs/relax_step.lmp",
     {"quasistatic": 8, "aggregate_quasistatic": 1, "fit_flow": 1, "figure": 7, "all": 1}),
    # shared by the compressions, the statics and the quasi-static runs (and so, through
    # the packings, the shear runs)
    ("lammps_inputs/fire_timestep.lmp", EVERY_LAMMPS_JOB),
    # the plugin: every LAMMPS job
    ("plugin/spg_kernel.h", EVERY_LAMMPS_JOB),
    ("plugin/CMakeLists.txt", EVERY_LAMMPS_JOB),
], ids=["in.shear", "relax_step", "fire_timestep", "kernel", "cmake"])
def test_a_code_edit_reruns_exactly_the_jobs_that_read_it(project: Path, campaign: Path,
                                                          part: str, expected):
    """By content (analysis/codehash.py), not by modification time: the edit restored, the
    campaign is up to date again."""
    with _edited(project.parent / part, lambda text: text + "\n# an edit\n"):
        assert _planned_rules(project, campaign) == expected
    assert _planned_rules(project, campaign) == {}


def test_every_run_records_the_hash_of_its_code(project: Path, campaign: Path):
    from analysis.codehash import job_code_hash

    results = campaign / "results" / "tiny"
    for job, folder in (("shear", "shear"), ("quasistatic", "quasistatic")):
        runs = sorted((results / folder).rglob("stress.h5"))
        assert runs
        hashes = {read_timeseries(h5)[1]["code_hash"] for h5 in runs}
        assert hashes == {job_code_hash(job, project.parent)}, job


def _tables(workdir: Path) -> dict[str, pd.DataFrame]:
    folder = workdir / "results" / "tiny" / "tables"
    return {name: pd.read_csv(folder / f"{name}.csv") for name in TABLES}


def _assert_same_tables(workdir: Path, reference: Path) -> None:
    """Every table of ``workdir`` is the one of the uninterrupted campaign ``reference``: the
    runs are deterministic, and a resumed run is the uninterrupted one bit for bit. The fits
    to a relative 1e-9: an ill-conditioned interval (k_hi ~ 1e4 at N = 64) moves by 1e-12
    between two fits of the same table (BLAS reductions in another order)."""
    tables, expected = _tables(workdir), _tables(reference)
    for name in TABLES:
        pd.testing.assert_frame_equal(tables[name], expected[name], check_exact=False,
                                      rtol=1e-9 if name.startswith("fits") else 1e-12,
                                      obj=f"table {name}")


def _kill_when(process: subprocess.Popen, ready: Callable[[], bool], what: str,
               timeout: float = 600.0) -> None:
    """Kill the Snakemake ``process`` and all its jobs (SIGKILL, as a lost node or an
    out-of-memory killer would) as soon as ``ready()``; fail if it ends before."""
    deadline = time.monotonic() + timeout
    while not ready():
        assert process.poll() is None, f"the campaign ended before {what}"
        assert time.monotonic() < deadline, f"no {what} within {timeout} s"
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=60)


def _chain_midway(results: Path) -> bool:
    """Whether some shear chain has a finished rate and a checkpoint of a lower one."""
    return any(list(h5.parents[2].glob(f"rate_G~*/{h5.parent.name}/checkpoint.json"))
               for h5 in (results / "shear").rglob("stress.h5"))


def test_an_interrupted_campaign_resumes_to_the_same_tables(project: Path, campaign: Path,
                                                            tmp_path: Path):
    """The statics first (as a user who looks at them before the flow runs), then the rest,
    killed during the quasi-static runs and again in the middle of the shear chains: each
    time the dry run plans the rest, and the resumed campaign ends with the uninterrupted
    one's tables."""
    results = tmp_path / "results" / "tiny"
    args = ["--cores", "2", "--configfile", str(TINY)]
    first = snakemake("results/tiny/tables/statics.csv", *args, cwd=tmp_path,
                      snakefile=project, timeout=600)
    assert first.returncode == 0, first.stdout[-3000:] + first.stderr[-3000:]
    # no shear run's input exists yet: no input, param or resource function may open one
    assert _planned_rules(project, tmp_path)["shear"] == 60
    stages = [
        ("a quasi-static checkpoint",
         lambda: any((results / "quasistatic").rglob("checkpoint.json"))),
        ("a shear chain midway", lambda: _chain_midway(results)),
    ]
    for what, ready in stages:
        with open(tmp_path / "killed.out", "w") as out:
            process = start_snakemake(*args, cwd=tmp_path, stdout=out, snakefile=project)
            _kill_when(process, ready, what)
        unlock = snakemake("--unlock", "--configfile", str(TINY), cwd=tmp_path,
                           snakefile=project)
        assert unlock.returncode == 0, unlock.stderr[-3000:]
        assert _planned_rules(project, tmp_path)["shear"] > 0, what
    last = snakemake(*args, cwd=tmp_path, snakefile=project, timeout=900)
    assert last.returncode == 0, last.stdout[-3000:] + last.stderr[-3000:]
    _assert_same_tables(tmp_path, campaign)


def test_a_campaign_missing_two_rates_of_a_chain_resumes_to_the_same_tables(
        project: Path, campaign: Path, tmp_path: Path):
    """Two consecutive rates of one chain missing, as after an interruption before the tables
    (the case that stopped the dry run while params read the previous rate's series): the
    dry run plans them, the rates below them (their starts changed) and the tables on, and
    the campaign ends with the same tables."""
    work = tmp_path / "work"
    shutil.copytree(campaign, work, ignore=shutil.ignore_patterns("locks"))
    results = work / "results" / "tiny"
    chain = results / "shear" / "law~power1.5" / "nearfield~none" / "phi~0.85"
    for rate in ("0.01", "0.001"):
        for name in ("stress.h5", "final.data"):
            (chain / f"rate_G~{rate}" / "seed~1" / name).unlink()
    for folder in ("tables", "figures"):
        shutil.rmtree(results / folder)
    assert _planned_rules(project, work) == {
        "shear": 4, "aggregate_statics": 1, "aggregate_quasistatic": 1, "fit_statics": 1,
        "aggregate_flow": 1, "fit_flow": 1, "figure": 7, "all": 1}
    result = snakemake("--cores", "2", "--configfile", str(TINY), cwd=work,
                       snakefile=project, timeout=600)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    _assert_same_tables(work, campaign)


def test_tables_cover_the_grid(campaign: Path):
    config = load_config(TINY)
    tables = campaign / "results" / "tiny" / "tables"
    statics = pd.read_csv(tables / "statics.csv")
    assert len(statics) == len(config["laws"]) * len(config["phi"]) * len(config["seeds"])
    # a 64-particle packing can rearrange under the smallest quasi-static shear, so one
    # G_shear may come out negative; the stretch modulus drops axes that rearrange
    assert (statics["G"] > 0).all()
    # every packing mechanically stable (the compressions push unstable ones off their saddle)
    assert (statics["lambda_min"] > statics["lambda_tol"]).all()
    assert (statics["lambda_tol"] > 0).all()
    assert (statics["G_shear"] > 0).mean() >= 0.75
    assert (statics["Z_no_rattlers"] >= 6.0).all()  # jammed: at least isostatic
    flow = pd.read_csv(tables / "flow.csv")
    rates = sorted(flow["rate_G"].round(12).unique())
    np.testing.assert_allclose(rates, sorted(config["shear"]["rates"]), rtol=1e-6)
    assert set(flow["nearfield"]) == {"none", "ehd", "mu"}


def test_steady_average_is_traceable_to_the_hdf5_file(campaign: Path):
    """Recompute one steady average from the run's time series, independently."""
    config = load_config(TINY)
    flow = pd.read_csv(campaign / "results" / "tiny" / "tables" / "flow.csv")
    row = flow[(flow["law"] == "power1.5") & (flow["nearfield"] == "none")].iloc[0]
    path = (
        campaign
        / "results"
        / "tiny"
        / "shear"
        / "law~power1.5"
        / "nearfield~none"
        / f"phi~{row['phi']:g}"
        / f"rate_G~{row['rate_G']:g}"
        / f"seed~{row['seed']}"
        / "stress.h5"
    )
    frame, attrs = read_timeseries(path)
    # the stop rule put the start of the steady window into the file
    assert row["strain_transient"] == attrs["strain_transient"]
    assert attrs["stop_reason"] == row["stop_reason"]
    steady = frame["strain"] >= attrs["strain_transient"]
    sigma = frame.loc[steady, "sigma_xy"].mean()
    n1 = (frame.loc[steady, "sigma_xx"] - frame.loc[steady, "sigma_yy"]).mean()
    assert row["sigma"] == pytest.approx(sigma, rel=1e-12)
    assert row["N1"] == pytest.approx(n1, rel=1e-10, abs=1e-15)
    assert attrs["law"] == "power1.5" and attrs["seed"] == row["seed"]
    assert attrs["config"]["campaign"] == "tiny"
    assert attrs["versions"]["lammps"].startswith("2025.7.22")
    end = frame["strain"].iloc[-1]
    if attrs["stop_reason"] == "strain_max":
        assert end == pytest.approx(config["shear"]["strain_max"], rel=0.01)
    else:  # stopped at its precision: an error of at most precision x |mean|
        assert attrs["stop_reason"] == "precision"
        assert end < config["shear"]["strain_max"]
        assert attrs["steady_sem"] <= config["shear"]["precision"] * abs(attrs["steady_mean"])


def test_quasistatic_runs_record_their_protocol(campaign: Path):
    """Every quasi-static run: per-step series, stress drops, and why it stopped."""
    config = load_config(TINY)
    qs = pd.read_csv(campaign / "results" / "tiny" / "tables" / "quasistatic.csv")
    assert len(qs) == len(config["laws"]) * len(config["phi"]) * len(config["seeds"])
    assert set(qs["stop_reason"]) <= {"precision", "strain_max"}
    assert (qs["sigma_y"] > 0).all() and (qs["n_events"] > 0).all()
    path = campaign / "results" / "tiny" / "quasistatic" / "law~power1.5" / "phi~0.85"
    frame, attrs = read_timeseries(path / "seed~1" / "stress.h5")
    dgamma = config["quasistatic"]["dgamma"]
    np.testing.assert_allclose(np.diff(frame["strain"]), dgamma, rtol=1e-9)
    assert (frame["fnorm"] <= 1.0001 * attrs["ftol"]).all()  # every step relaxed
    assert attrs["relax"] == config["quasistatic"]["relax"]
    assert attrs["config"]["quasistatic"] == config["quasistatic"]


def test_runtime_estimates_take_the_time_step_of_each_run(campaign: Path):
    """The estimate behind a shear run's time limit and checkpoints assumes the time step the
    run then takes: from the stiffness of its start state (packing or previous rate); for
    the adaptive step, whose steps vary, its first step, and a mean step within 3x of the one
    it took (the time limits are 3x the estimate: jobs.time_limit_factor)."""
    config = load_config(TINY)
    results = campaign / "results" / "tiny"
    rates = [format(r, ".6g") for r in sorted(config["shear"]["rates"], reverse=True)]
    runs = sorted((results / "shear").rglob("stress.h5"))
    assert len(runs) > 0
    taken = set()
    for h5 in runs:
        frame, attrs = read_timeseries(h5)
        law, phi = attrs["law"], format(attrs["phi"], ".6g")
        i = rates.index(format(attrs["rate"], ".6g"))
        previous = None
        if i > 0:
            previous = h5.parents[2] / f"rate_G~{rates[i - 1]}" / h5.parent.name / "stress.h5"
        # each plain run takes the cheapest expected integrator (shear.integrator adaptive),
        # the near-field runs forward Euler
        modulus = results / "statics" / f"law~{law}" / f"phi~{phi}" / "modulus.json"
        expected = runtime.shear_integrator(config, law, attrs["nearfield"],
                                            attrs["rate_Estar"], attrs["seed"], modulus, previous)
        assert attrs["integrator"] == expected, h5
        if expected != "euler":
            assert attrs["nearfield"] == "none", h5
        taken.add(expected)
        if expected == "adaptive":
            first = runtime.shear_time_step(1.0 / attrs["G"], config["shear"]["dt_implicit"],
                                            config["shear"]["strain_step_max"],
                                            attrs["rate_Estar"])
            assert attrs["dt"] == pytest.approx(first, rel=1e-9), h5
            model = runtime.adaptive_steps_per_strain(attrs["rate_Estar"] / attrs["G"],
                                                      config["shear"]["strain_step_max"])
            assert 1 / 3 <= attrs["steps_per_strain"] / model <= 3, h5
        else:
            estimated = runtime.shear_job_time_step(
                config, attrs["rate_Estar"], attrs["seed"], modulus, previous,
                attrs["integrator"])
            # the same bound, Lanczos's top Ritz value plus its residual, of the same state (to
            # 1e-6; the end state's was up to 30% off while it was taken after the checkpoint,
            # whose write_restart rebuilds the ghosts under the neighbour lists)
            assert attrs["dt"] == pytest.approx(estimated, rel=1e-4), h5
        assert attrs["stop_rule"]["chunk_strain"] == config["shear"]["strain_restart"]
    assert taken == {"euler", "implicit", "adaptive"}


def test_every_script_writes_its_log(campaign: Path):
    """Each job of a Python script opens its rule's log with the rule and its wildcards
    (analysis.logs.configure_logging), and what the script reports follows."""
    config = load_config(TINY)
    opened: dict[str, int] = {}
    for log in (campaign / "logs" / "tiny").rglob("*.log"):
        match = re.search(r"INFO (\w+): rule \1\b", log.read_text())
        if match:
            opened[match.group(1)] = opened.get(match.group(1), 0) + 1
    points = len(config["laws"]) * len(config["phi"])
    assert opened == {
        "packing": len(config["seeds"]), "modulus": points, "aggregate_statics": 1,
        "aggregate_quasistatic": 1, "aggregate_flow": 1, "fit_statics": 1, "fit_flow": 1,
        "figure": len(FIGURE_NAMES),
    }


def test_report_has_every_figure_with_its_caption(project: Path, campaign: Path):
    report = campaign / "report.html"
    result = snakemake("--configfile", str(TINY), "--report", str(report), cwd=campaign,
                       snakefile=project)
    assert result.returncode == 0, result.stderr[-3000:]
    html = report.read_text(errors="replace")
    for name in FIGURE_NAMES:
        assert f"{name}.png" in html, name
    assert "Herschel-Bulkley" in html and "master" in html
