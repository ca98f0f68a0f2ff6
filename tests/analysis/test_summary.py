"""The summary a campaign run ends with (analysis/summary.py), on small synthetic tables."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from synthetic_campaign import make_flow, make_quasistatic, make_statics

from analysis import flow_fits, statics_fits, summary, tables
from analysis.io import write_table

NAN = math.nan


def _flow() -> pd.DataFrame:
    """flow.csv: two runs at strain_max, one ordered (the columns of analysis.campaign)."""
    rows = [
        ("power1.5", "none", 0.0, 0.7, 1, 1e-4, "strain_max", 0.02, False),
        ("power1.5", "none", 0.0, 0.7, 2, 1e-1, "precision", 0.31, True),
        ("power1.5", "none", 0.0, 0.8, 1, 1e-2, "precision", 0.03, False),
        ("piecewise", "mu", 0.1, 0.8, 2, 1e-3, "strain_max", 0.01, False),
    ]
    frame = pd.DataFrame(rows, columns=["law", "nearfield", "mu", "phi", "seed", "rate_G",
                                        "stop_reason", "layering", "ordered"])
    frame["rate_Estar"] = frame["rate_G"] * 0.01
    for column in ("sigma", "N1", "N2", "sigma_sem", "N1_sem", "N2_sem"):
        frame[column] = 1e-3
    frame["strain_total"] = 5.0
    frame["strain_transient"] = 1.0
    return frame


def _quasistatic() -> pd.DataFrame:
    """quasistatic.csv with one run at strain_max."""
    frame = make_quasistatic(seeds=(1, 2))
    frame = frame[frame["phi"].isin([0.70, 0.75]) & frame["law"].isin(["power5"])].copy()
    frame["stop_reason"] = "precision"
    frame.loc[(frame["phi"] == 0.70) & (frame["seed"] == 2), "stop_reason"] = "strain_max"
    return frame


def _fits_hb() -> pd.DataFrame:
    rows = [
        # free yield at its bound 0, with an interval through zero
        dict(law="power1.5", nearfield="none", mu=0.0, phi=0.7, quantity="sigma",
             yield_source="free", **{"yield": 0.0, "yield_lo": -2e-4, "yield_hi": 3e-4},
             k=0.1, k_lo=0.05, k_hi=0.2, m=0.5, m_lo=0.4, m_hi=0.6,
             reason="at bound: yield = 0 (lower)"),
        # a good held fit
        dict(law="power1.5", nearfield="none", mu=0.0, phi=0.7, quantity="sigma",
             yield_source="quasistatic", **{"yield": 1e-3, "yield_lo": 9e-4, "yield_hi": 1.1e-3},
             k=0.1, k_lo=0.05, k_hi=0.2, m=0.5, m_lo=0.4, m_hi=0.6, reason=""),
        # a held -N2 whose quasi-static value is not resolved from zero
        dict(law="power1.5", nearfield="none", mu=0.0, phi=0.7, quantity="-N2",
             yield_source="quasistatic", **{"yield": 1e-5, "yield_lo": -2e-5, "yield_hi": 4e-5},
             k=0.01, k_lo=0.005, k_hi=0.02, m=0.5, m_lo=0.3, m_hi=0.7, reason=""),
        # a fit not made
        dict(law="piecewise", nearfield="mu", mu=0.1, phi=0.8, quantity="N1",
             yield_source="free", **{"yield": NAN, "yield_lo": NAN, "yield_hi": NAN},
             k=NAN, k_lo=NAN, k_hi=NAN, m=NAN, m_lo=NAN, m_hi=NAN,
             reason="3 usable points (need 4)"),
    ]
    return pd.DataFrame(rows)


def _fits_master() -> pd.DataFrame:
    rows = [
        dict(law="power3", nearfield="none", mu=0.0, scaling="G", quantity="sigma",
             yield_source="quasistatic", **{"yield": 1.0, "yield_lo": NAN, "yield_hi": NAN},
             k=100.0, k_lo=80.0, k_hi=120.0, m=0.45, m_lo=0.4, m_hi=0.5, reason=""),
        dict(law="power3", nearfield="none", mu=0.0, scaling="gamma_y", quantity="N1",
             yield_source="quasistatic", **{"yield": 0.5, "yield_lo": 0.4, "yield_hi": 0.6},
             k=10.0, k_lo=-5.0, k_hi=25.0, m=2.0, m_lo=NAN, m_hi=NAN,
             reason="at bound: m = 2 (upper)"),
    ]
    return pd.DataFrame(rows)


def _fits_statics() -> pd.DataFrame:
    rows = [
        dict(law="power1.5", quantity="G_fixed", phi_c=0.64, phi_c_lo=0.63, phi_c_hi=0.65,
             exponent=1.0, exponent_lo=NAN, exponent_hi=NAN, prefactor=0.4, prefactor_lo=0.3,
             prefactor_hi=0.5, Z_c=NAN, Z_c_lo=NAN, Z_c_hi=NAN, reason=""),
        dict(law="power1.5", quantity="Z", phi_c=0.64, phi_c_lo=0.6, phi_c_hi=0.68,
             exponent=0.5, exponent_lo=-0.1, exponent_hi=1.1, prefactor=8.0, prefactor_lo=2.0,
             prefactor_hi=14.0, Z_c=6.0, Z_c_lo=5.0, Z_c_hi=7.0, reason=""),
        dict(law="piecewise", quantity="G_fixed", phi_c=NAN, phi_c_lo=NAN, phi_c_hi=NAN,
             exponent=NAN, exponent_lo=NAN, exponent_hi=NAN, prefactor=NAN, prefactor_lo=NAN,
             prefactor_hi=NAN, Z_c=NAN, Z_c_lo=NAN, Z_c_hi=NAN,
             reason="the piecewise law has no single exponent: only the free fit"),
    ]
    return pd.DataFrame(rows)


@pytest.fixture
def campaign(tmp_path):
    """results/<campaign>/tables with every table the summary reads, written as the workflow
    writes them (analysis.io.write_table)."""
    results = tmp_path / "results" / "synthetic"
    folder = results / "tables"
    for name, frame in [("flow", _flow()), ("quasistatic", _quasistatic()),
                        ("fits_hb", _fits_hb()), ("fits_master", _fits_master()),
                        ("fits_statics", _fits_statics())]:
        write_table(frame, folder / f"{name}.csv")
    return results


def test_runs_at_strain_max_and_ordered_runs(campaign):
    flow = summary.read_rows(campaign / "tables" / "flow.csv")
    assert summary.strain_max_runs(flow, summary.flow_label) == [
        "power1.5 none phi=0.7 rate_G=0.0001 seed=1",
        "piecewise mu=0.1 phi=0.8 rate_G=0.001 seed=2",
    ]
    assert summary.ordered_runs(flow) == [
        "power1.5 none phi=0.7 rate_G=0.1 seed=2 (layering 0.31)"]
    qs = summary.read_rows(campaign / "tables" / "quasistatic.csv")
    assert summary.strain_max_runs(qs, summary.quasistatic_label) == ["power5 phi=0.7 seed=2"]


def test_fits_at_a_bound_or_through_zero_and_fits_not_made(campaign):
    rows = {name: summary.read_rows(campaign / "tables" / f"{name}.csv")
            for name in summary.FIT_TABLES}
    assert summary.flagged_fits("fits_hb", rows["fits_hb"]) == (
        ["power1.5 none phi=0.7 sigma free: at bound: yield = 0 (lower); "
         "yield in [-0.0002, 0.0003]",
         "power1.5 none phi=0.7 -N2 quasistatic: yield in [-2e-05, 4e-05]"],
        ["piecewise mu=0.1 phi=0.8 N1 free: 3 usable points (need 4)"],
    )
    assert summary.flagged_fits("fits_master", rows["fits_master"]) == (
        ["power3 none vs gamma_y N1 quasistatic: at bound: m = 2 (upper); k in [-5, 25]"],
        [],
    )
    assert summary.flagged_fits("fits_statics", rows["fits_statics"]) == (
        ["power1.5 Z: exponent in [-0.1, 1.1]"],
        ["piecewise G_fixed: the piecewise law has no single exponent: only the free fit"],
    )


def test_the_whole_summary(campaign, tmp_path):
    expected = [str(campaign / "tables" / f"{name}.csv") for name in (
        "flow", "quasistatic", "fits_hb", "fits_master", "fits_statics", "flow_mean")]
    text = summary.campaign_summary(campaign, expected, now=0)
    body = text.split("\n", 2)[2]  # after the title and its blank line
    tables_dir = campaign / "tables"
    assert body == "\n".join([
        "Tables and figures written (5):",
        *(f"    {tables_dir}/{name}.csv"
          for name in ("flow", "quasistatic", "fits_hb", "fits_master", "fits_statics")),
        "Not made (not asked for, or failed) (1):",
        f"    {tables_dir}/flow_mean.csv",
        "",
        "Runs stopped at strain_max rather than by precision:",
        "  shear runs (flow.csv): 2 of 4",
        "      power1.5 none phi=0.7 rate_G=0.0001 seed=1",
        "      piecewise mu=0.1 phi=0.8 rate_G=0.001 seed=2",
        "  quasi-static runs (quasistatic.csv): 1 of 4",
        "      power5 phi=0.7 seed=2",
        "",
        "Ordered runs (kept out of the fits): 1 of 4",
        "    power1.5 none phi=0.7 rate_G=0.1 seed=2 (layering 0.31)",
        "",
        "Fits at a bound or with a 95% interval through zero:",
        "  fits_statics.csv: 1 of 3",
        "      power1.5 Z: exponent in [-0.1, 1.1]",
        "  fits_hb.csv: 2 of 4",
        "      power1.5 none phi=0.7 sigma free: at bound: yield = 0 (lower); "
        "yield in [-0.0002, 0.0003]",
        "      power1.5 none phi=0.7 -N2 quasistatic: yield in [-2e-05, 4e-05]",
        "  fits_master.csv: 1 of 2",
        "      power3 none vs gamma_y N1 quasistatic: at bound: m = 2 (upper); k in [-5, 25]",
        "",
        "Fits not made:",
        "  fits_statics.csv: 1 of 3",
        "      piecewise G_fixed: the piecewise law has no single exponent: only the free fit",
        "  fits_hb.csv: 1 of 4",
        "      piecewise mu=0.1 phi=0.8 N1 free: 3 usable points (need 4)",
        "",
    ])
    assert text.startswith(f"Campaign synthetic: summary of {campaign} (")


def test_a_run_that_made_one_table_prints_what_exists(tmp_path):
    """A target that built only flow.csv: the rest is named as not written, nothing fails."""
    results = tmp_path / "results" / "part"
    write_table(_flow(), results / "tables" / "flow.csv")
    expected = [str(results / "tables" / name) for name in ("flow.csv", "fits_hb.csv")]
    text = summary.campaign_summary(results, expected)
    assert f"Tables and figures written (1):\n    {results}/tables/flow.csv\n" in text
    assert f"Not made (not asked for, or failed) (1):\n    {results}/tables/fits_hb.csv\n" in text
    assert "  shear runs (flow.csv): 2 of 4\n" in text
    assert "  quasistatic.csv: not written\n" in text
    assert "Ordered runs (kept out of the fits): 1 of 4\n" in text
    for name in summary.FIT_TABLES:
        assert f"  {name}.csv: not written\n" in text
    assert text.endswith("Fits not made: none\n")
    # nothing at all, and a table without the column a part needs
    empty = summary.campaign_summary(tmp_path / "results" / "none")
    assert "Tables and figures written (0):\n    none\n" in empty
    write_table(_flow().drop(columns=["stop_reason", "ordered"]),
                results / "tables" / "flow.csv")
    text = summary.campaign_summary(results, expected)
    assert "  flow.csv: no stop_reason column\n" in text
    assert "Ordered runs (kept out of the fits): flow.csv has no ordered column\n" in text


def test_on_success_writes_summary_txt_and_on_error_names_the_logs(campaign, tmp_path,
                                                                     capsys):
    logs = tmp_path / "logs" / "synthetic"
    text = summary.on_success(campaign, logs)
    assert (logs / "summary.txt").read_text() == text
    assert "Ordered runs (kept out of the fits): 1 of 4" in capsys.readouterr().out
    message = summary.on_error(logs, [".snakemake/log/x.snakemake.log"])  # as Snakemake gives it
    assert f"job logs: {logs}/" in message
    assert "Snakemake's log: .snakemake/log/x.snakemake.log\n" in message
    assert message in capsys.readouterr().err
    assert "Snakemake's log: a.log\n" in summary.on_error(logs, "a.log")


def test_on_success_never_raises(tmp_path, capsys):
    """A results path that is a file: the summary cannot be made, the run is not failed."""
    results = tmp_path / "results"
    results.write_text("not a folder")
    assert summary.on_success(results, tmp_path / "logs" / "x", ["a"]) != ""  # made anyway
    (tmp_path / "logs").mkdir(exist_ok=True)
    (tmp_path / "logs" / "y").write_text("a file where the logs folder should be")
    assert summary.on_success(results, tmp_path / "logs" / "y") == ""
    assert "summary: not made" in capsys.readouterr().err


def test_the_columns_it_reads_are_those_of_the_real_tables(tmp_path):
    """The fit tables as analysis.tables makes them from the synthetic campaign: the summary
    flags exactly the rows at a bound or with an interval through zero."""
    def part(frame):  # two laws, three phi: enough for every kind of row, and quick
        return frame[frame["law"].isin(["power1.5", "piecewise"])
                     & frame["phi"].isin([0.70, 0.75, 0.80])]

    flow = part(make_flow()).copy()
    # a curve without a yield stress (its free yield goes to the bound 0), and one of three
    # rates (its fits are not made)
    none = (flow["law"] == "power1.5") & (flow["phi"] == 0.75)
    for q in ("sigma", "N1", "N2"):
        flow.loc[none, q] = flow.loc[none, q] - flow.loc[none & (flow["rate_Estar"] == min(
            flow["rate_Estar"])), q].mean() * 0.999
    few = (flow["law"] == "piecewise") & (flow["nearfield"] == "ehd") & (flow["phi"] == 0.70)
    flow = flow[~few | (flow["rate_Estar"] < 1e-4)]
    flow_mean, statics = tables.flow_mean(flow), part(make_statics())
    qs_mean = tables.quasistatic_mean(part(make_quasistatic()))
    hb = flow_fits.fits_hb(flow_mean, qs_mean)
    made = {
        "fits_hb": hb,
        "fits_master": flow_fits.fits_master(flow_mean, hb, statics, qs_mean),
        "fits_statics": statics_fits.fits_statics(statics),
    }
    counts = {}
    for name, frame in made.items():
        write_table(frame, tmp_path / f"{name}.csv")
        flagged, unmade = summary.flagged_fits(name, summary.read_rows(tmp_path / f"{name}.csv"))
        reason = frame["reason"].fillna("")
        through_zero = np.zeros(len(frame), dtype=bool)
        for param in summary.FIT_PARAMS[name]:
            assert {param, f"{param}_lo", f"{param}_hi"} <= set(frame.columns)
            through_zero |= (frame[f"{param}_lo"] <= 0) & (frame[f"{param}_hi"] >= 0)
        at_bound = reason.str.startswith(tables.AT_BOUND)
        usable = reason.eq("") | at_bound
        assert len(flagged) == int((usable & (at_bound | through_zero)).sum()), name
        assert len(unmade) == int((~usable).sum()), name
        counts[name] = (len(flagged), len(unmade))
    assert all(n > 0 for n in counts["fits_hb"]), counts  # the check is not empty
    assert counts["fits_statics"][1] > 0, counts
    assert summary.AT_BOUND == tables.AT_BOUND
