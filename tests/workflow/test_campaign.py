"""The tiny campaign end to end: real LAMMPS runs, real Snakemake, real HDF5 files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from snakemake_runner import TINY, load_config, snakemake

from analysis.io import read_timeseries

pytestmark = [pytest.mark.workflow, pytest.mark.slow]

TABLES = [
    "statics", "quasistatic", "quasistatic_mean", "flow", "flow_mean", "fits_statics",
    "fits_hb", "fits_master",
]
FIGURES = [
    "fig2_modulus",
    "fig3_contacts",
    "fig4_nearfield",
    "fig5_flow_curves",
    "fig6_master_curves",
    "fig7_alt_scaling",
    "figS2_yield_stress",
]


@pytest.fixture(scope="module")
def campaign(tmp_path_factory) -> Path:
    """Working directory of one complete run of the tiny campaign."""
    workdir = tmp_path_factory.mktemp("tiny")
    result = snakemake("--cores", "2", "--configfile", str(TINY), cwd=workdir, timeout=900)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return workdir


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
    for name in FIGURES:
        for ext in ("png", "pdf"):
            assert (results / "figures" / f"{name}.{ext}").stat().st_size > 1000


def test_second_run_has_nothing_to_do(campaign: Path):
    result = snakemake("--cores", "2", "--configfile", str(TINY), cwd=campaign)
    assert result.returncode == 0, result.stderr
    assert "Nothing to be done" in result.stdout + result.stderr


def test_tables_cover_the_grid(campaign: Path):
    config = load_config(TINY)
    tables = campaign / "results" / "tiny" / "tables"
    statics = pd.read_csv(tables / "statics.csv")
    assert len(statics) == len(config["laws"]) * len(config["phi"]) * len(config["seeds"])
    # a 64-particle packing can rearrange under the smallest quasi-static shear, so one
    # G_shear may come out negative; the stretch modulus drops axes that rearrange
    assert (statics["G"] > 0).all()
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


def test_report_has_every_figure_with_its_caption(campaign: Path):
    report = campaign / "report.html"
    result = snakemake("--configfile", str(TINY), "--report", str(report), cwd=campaign)
    assert result.returncode == 0, result.stderr[-3000:]
    html = report.read_text(errors="replace")
    for name in FIGURES:
        assert f"{name}.png" in html, name
    assert "Herschel-Bulkley" in html and "master" in html
