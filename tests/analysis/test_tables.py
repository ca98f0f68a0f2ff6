"""Campaign tables built from a synthetic campaign with known laws."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats
from synthetic_campaign import (
    EPS0,
    G0,
    GAMMA_Y,
    LAWS,
    MASTER,
    PHI_C,
    PHIS,
    RATES,
    SEEDS,
    make_quasistatic,
    true_hb,
)

from analysis import flow_fits, statics_fits, tables
from analysis.fits import fit_master_curve


def row(frame: pd.DataFrame, **where) -> pd.Series:
    mask = np.ones(len(frame), dtype=bool)
    for column, value in where.items():
        mask &= frame[column] == value
    assert mask.sum() == 1, where
    return frame[mask].iloc[0]


def inside(r: pd.Series, name: str, value: float) -> bool:
    return r[f"{name}_lo"] <= value <= r[f"{name}_hi"]


@pytest.mark.parametrize(
    ("law", "n"), [("power1.5", 1.5), ("power3", 3.0), ("power5", 5.0), ("piecewise", None)]
)
def test_law_exponent(law, n):
    assert tables.law_exponent(law) == n


@pytest.mark.parametrize("law", ["hertz", "power", "power-1"])
def test_unknown_law(law):
    with pytest.raises(ValueError, match=f"^unknown force law '{law}': expected 'power<n>' or "
                       "'piecewise'$"):
        tables.law_exponent(law)


def test_require_columns(flow):
    tables.require_columns(flow, tables.FLOW_COLUMNS, "flow")
    with pytest.raises(KeyError, match=r"flow lacks column\(s\) \['ordered', 'N2_sem'\]"):
        tables.flow_mean(flow.drop(columns=["N2_sem", "ordered"]))


def test_flow_mean(flow):
    mean = tables.flow_mean(flow)
    n_curves = len(flow.groupby(["law", "nearfield", "mu", "phi", "rate_Estar"]))
    assert len(mean) == n_curves
    assert (mean["n_seeds"] == len(SEEDS)).all()
    r = row(mean, law="power3", nearfield="none", phi=0.8, rate_Estar=RATES[2])
    seeds = flow[(flow["law"] == "power3") & (flow["phi"] == 0.8)
                 & (flow["rate_Estar"] == RATES[2])]
    assert r["sigma"] == pytest.approx(seeds["sigma"].mean())
    assert r["N2_std"] == pytest.approx(seeds["N2"].std(ddof=1))
    assert r["sigma_err"] == pytest.approx(r["sigma_std"] / np.sqrt(3))
    ordered = mean[mean["ordered"]]
    assert len(ordered) == 1 and ordered["n_ordered"].iloc[0] == 1


def test_flow_mean_single_seed_uses_sem(flow):
    one = flow[flow["seed"] == 1]
    mean = tables.flow_mean(one)
    assert mean["sigma_std"].isna().all()
    assert np.allclose(mean["sigma_err"], one.sort_values(
        ["law", "nearfield", "mu", "phi", "rate_Estar"])["sigma_sem"].to_numpy())


def test_fits_statics_recovers_laws(statics):
    fits = statics_fits.fits_statics(statics)
    assert set(fits["quantity"]) == {"G_fixed", "G_free", "Z", "Z_iso", "eps"}
    for law, n in LAWS.items():
        fixed = row(fits, law=law, quantity="G_fixed")
        if law == "piecewise":
            assert np.isnan(fixed["phi_c"]) and "piecewise" in fixed["reason"]
        else:
            assert fixed["reason"] == "" and fixed["exponent"] == n - 0.5
            assert inside(fixed, "phi_c", PHI_C) and inside(fixed, "prefactor", G0[law])
            free = row(fits, law=law, quantity="G_free")
            assert inside(free, "exponent", n - 0.5) and inside(free, "phi_c", PHI_C)
        z = row(fits, law=law, quantity="Z_iso")
        assert z["Z_c"] == 6.0 and inside(z, "exponent", 0.5) and inside(z, "phi_c", PHI_C)
        eps = row(fits, law=law, quantity="eps")
        assert inside(eps, "prefactor", EPS0) and inside(eps, "phi_c", PHI_C)
        assert eps["exponent"] == 1.0 and eps["n_points"] == len(PHIS) * len(SEEDS)
    assert statics_fits.critical_phi(fits, "power3") == pytest.approx(PHI_C, abs=0.01)
    assert np.isfinite(statics_fits.critical_phi(fits, "piecewise"))


def test_critical_phi_passes_over_a_fit_pinned_at_a_bound(statics):
    """A G fit whose exponent ran to its bound (the piecewise law's, phi_c 0.2) gives no
    phi_c: the mean overlap's does."""
    fits = statics_fits.fits_statics(statics)
    free = (fits["law"] == "piecewise") & (fits["quantity"] == "G_free")
    fits.loc[free, ["phi_c", "reason"]] = [0.21, "at bound: exponent = 20 (upper)"]
    eps = row(fits, law="piecewise", quantity="eps")["phi_c"]
    assert statics_fits.critical_phi(fits, "piecewise") == eps
    fits.loc[fits["quantity"] == "eps", "reason"] = "at bound: phi_c = 0.7 (upper)"
    assert np.isnan(statics_fits.critical_phi(fits, "piecewise"))


def test_fits_statics_too_few_phi(statics):
    fits = statics_fits.fits_statics(statics[statics["phi"].isin([0.8, 0.9])])
    assert row(fits, law="power3", quantity="G_fixed")["reason"] == ""
    free = row(fits, law="power3", quantity="G_free")
    assert np.isnan(free["exponent"]) and "distinct phi" in free["reason"]


def test_fits_hb(flow):
    fits = flow_fits.fits_hb(tables.flow_mean(flow))
    n_curves = len(flow.groupby(["law", "nearfield", "mu", "phi"]))
    assert len(fits) == 3 * n_curves
    ok = fits[fits["reason"] == ""]
    sigma = ok[ok["quantity"] == "sigma"]
    truth = np.array([true_hb(law, phi, "sigma", nearfield, mu)[0] for law, phi, nearfield, mu
                      in zip(sigma["law"], sigma["phi"], sigma["nearfield"], sigma["mu"],
                             strict=True)])
    covered = (sigma["yield_lo"] <= truth) & (truth <= sigma["yield_hi"])
    assert covered.mean() >= 0.85
    assert sigma["weighted"].all()
    short = fits[(fits["law"] == "power3") & (fits["phi"] == 0.9)]
    assert short["yield"].isna().all() and short["reason"].str.contains("3 usable").all()
    excluded = row(fits, law="power1.5", phi=0.7, quantity="N1")
    assert excluded["n_points"] == len(RATES) - 1 and excluded["n_ordered"] == 1


def test_fits_master(statics, flow):
    mean = tables.flow_mean(flow)
    hb = flow_fits.fits_hb(mean)
    master = flow_fits.fits_master(mean, hb, statics)
    assert set(master["scaling"]) == {"G", "gamma_y"}
    for law in ("power1.5", "power3", "power5"):
        for quantity, (offset, _k, m) in MASTER.items():
            r = row(master, law=law, nearfield="none", scaling="G", quantity=quantity)
            assert r["reason"] == ""
            assert inside(r, "m", m), (law, quantity, r["m_lo"], r["m_hi"])
            if quantity == "sigma":
                assert r["yield"] == 1.0 and np.isnan(r["yield_lo"])
            else:
                assert r["yield"] == pytest.approx(offset, abs=0.3)
    r = row(master, law="power1.5", nearfield="none", scaling="G", quantity="sigma")
    assert r["n_phi"] == len(PHIS)
    assert r["k"] == pytest.approx(MASTER["sigma"][1], rel=0.3)


def test_master_data(statics, flow):
    mean = tables.flow_mean(flow)
    data = flow_fits.master_data(mean, flow_fits.fits_hb(mean), statics, "gamma_y")
    r = data[(data["law"] == "power1.5") & (data["quantity"] == "sigma")].iloc[0]
    assert r["x"] == pytest.approx(r["rate_Estar"] / r["gamma_y"] ** 2)
    assert r["gamma_y"] == pytest.approx(GAMMA_Y, rel=0.1)
    assert set(data["quantity"]) == {"sigma", "N1", "-N2"}
    assert (data[data["quantity"] == "-N2"]["y"] > 0).all()
    with pytest.raises(ValueError, match=r"^scaling='bogus': one of \("):
        flow_fits.master_data(mean, flow_fits.fits_hb(mean), statics, "bogus")


def test_empty_master_when_no_yield(statics, flow):
    mean = tables.flow_mean(flow)
    hb = flow_fits.fits_hb(mean)
    hb["yield"] = np.nan
    assert flow_fits.master_data(mean, hb, statics).empty
    assert flow_fits.fits_master(mean, hb, statics).empty


def test_unresolved_yield_stress_leaves_the_curve_out(statics, flow):
    mean = tables.flow_mean(flow)
    hb = flow_fits.fits_hb(mean)
    unresolved = (hb["law"] == "power1.5") & (hb["quantity"] == "sigma")
    hb.loc[unresolved, "yield_lo"] = -hb.loc[unresolved, "yield"]  # interval reaches zero
    data = flow_fits.master_data(mean, hb, statics)
    assert not (data["law"] == "power1.5").any()
    assert (data["law"] != "power1.5").any()


# ------------------------------------------------------------------------------------------
# Quasi-static (zero-rate) yield values


@pytest.fixture(scope="module")
def qs_mean() -> pd.DataFrame:
    return tables.quasistatic_mean(make_quasistatic())


def _qs_rows(law, phi, values, errors, **extra):
    rows = []
    for seed, (value, err) in enumerate(zip(values, errors, strict=True)):
        rows.append({"law": law, "phi": phi, "seed": seed, "N": 1000, "sigma_y": value,
                     "sigma_y_err": err, "N1_y": 0.5 * value, "N1_y_err": 0.5 * err,
                     "N2_y": -0.1 * value, "N2_y_err": 0.1 * err, "dgamma": 1e-4 * (seed + 1),
                     "strain_steady": 2.0 + seed, "strain_transient": 1.0, "n_events": 10,
                     "mean_drop": 1e-3, "stop_reason": "strain", "relax": "sd"} | extra)
    return rows


def test_quasistatic_mean_error_formula():
    """err = sqrt(max(s^2, mean(e_i^2)) / n): the scatter between seeds where it dominates,
    the runs' own errors where the seeds agree better than those allow, e_1 for one seed."""
    rows = (_qs_rows("power1.5", 0.8, [1.0, 1.1, 0.9], [0.01, 0.02, 0.02])  # scatter dominates
            + _qs_rows("power3", 0.8, [1.0, 1.001, 0.999], [0.05, 0.05, 0.05])  # own errors
            + _qs_rows("power5", 0.8, [2.0], [0.03])  # one seed
            + _qs_rows("piecewise", 0.8, [1.0, np.nan, 1.2], [0.01, 0.01, 0.01]))  # NaN run
    mean = tables.quasistatic_mean(pd.DataFrame(rows))
    assert tuple(mean.columns) == tables.QUASISTATIC_MEAN_COLUMNS
    scatter = row(mean, law="power1.5")
    assert scatter["sigma_y"] == pytest.approx(1.0)
    assert scatter["sigma_y_std"] == pytest.approx(0.1)
    assert scatter["sigma_y_err"] == pytest.approx(0.1 / np.sqrt(3))
    assert scatter["N1_y_err"] == pytest.approx(0.05 / np.sqrt(3))
    assert scatter["N2_y"] == pytest.approx(-0.1)
    assert scatter["n_seeds"] == 3 and scatter["n_events"] == 30 and scatter["N"] == 1000
    assert scatter["dgamma"] == pytest.approx(3e-4) and scatter["strain_steady"] == 3.0
    assert scatter["sigma_y_dof"] == 2  # the scatter of 3 seeds sets it: n - 1
    assert scatter["N1_y_dof"] == 2
    own = row(mean, law="power3")
    assert own["sigma_y_err"] == pytest.approx(0.05 / np.sqrt(3))
    assert own["sigma_y_dof"] == np.inf
    single = row(mean, law="power5")
    assert single["sigma_y_err"] == pytest.approx(0.03) and np.isnan(single["sigma_y_std"])
    assert single["n_seeds"] == 1 and single["sigma_y_dof"] == np.inf
    skipped = row(mean, law="piecewise")
    assert skipped["n_seeds"] == 2 and skipped["sigma_y"] == pytest.approx(1.1)
    assert skipped["sigma_y_err"] == pytest.approx(np.std([1.0, 1.2], ddof=1) / np.sqrt(2))
    assert skipped["sigma_y_dof"] == 1


@pytest.mark.parametrize(
    ("values", "errors", "err", "dof"),
    [
        # two seeds 20 errors apart: their scatter, with one degree of freedom
        ([1.0, 1.2], [0.01, 0.01], 0.2 / np.sqrt(2) / np.sqrt(2), 1.0),
        # two seeds closer than their errors allow: the errors, the normal quantile
        ([1.0, 1.01], [0.05, 0.03], np.sqrt((0.05**2 + 0.03**2) / 2 / 2), np.inf),
        # one seed: its own error
        ([2.0], [0.04], 0.04, np.inf),
        # an unknown run error: the scatter alone
        ([1.0, 1.1, np.nan], [np.nan, np.nan, 0.1], 0.1 / np.sqrt(2) / np.sqrt(2), 1.0),
    ],
)
def test_seed_mean_error_and_its_dof_rule(values, errors, err, dof):
    mean, std, got_err, got_dof = tables.seed_mean_error(np.array(values), np.array(errors))
    finite = np.array(values)[np.isfinite(values)]
    assert mean == pytest.approx(finite.mean())
    assert got_err == pytest.approx(err, rel=1e-12)
    assert got_dof == dof
    lo, hi = tables.held_interval(mean, got_err, got_dof)
    quantile = 12.706205 if dof == 1 else 1.959964
    assert hi - mean == pytest.approx(quantile * err, rel=1e-6)


def test_flow_mean_combines_scatter_and_run_errors():
    """flow_mean uses seed_mean_error: a point whose seeds scatter beyond their errors gets
    the scatter (1 dof), one whose seeds agree better than their errors allow gets the
    errors (normal quantile), not the std / sqrt(2) of DRIVER_VERSION 2 that ignored them."""
    base = {"law": "power3", "nearfield": "none", "mu": 0.0, "phi": 0.8, "ordered": False,
            "strain_total": 5.0, "N1": 0.1, "N2": -0.05, "N1_sem": 0.01, "N2_sem": 0.01}
    rows = []
    for rate, (s1, s2), sem in ((1e-3, (1.0, 1.3), 0.02), (1e-4, (0.5, 0.501), 0.05)):
        for seed, value in ((1, s1), (2, s2)):
            rows.append(base | {"seed": seed, "rate_Estar": rate, "rate_G": rate / 0.02,
                                "sigma": value, "sigma_sem": sem})
    mean = tables.flow_mean(pd.DataFrame(rows))
    fast = row(mean, rate_Estar=1e-3)
    assert fast["sigma_err"] == pytest.approx(0.3 / 2) and fast["sigma_dof"] == 1
    slow = row(mean, rate_Estar=1e-4)
    assert slow["sigma_err"] == pytest.approx(0.05 / np.sqrt(2)) and slow["sigma_dof"] == np.inf
    assert slow["sigma_err"] > slow["sigma_std"] / np.sqrt(2)


def test_quasistatic_mean_checks_columns_and_sizes():
    frame = pd.DataFrame(_qs_rows("power3", 0.8, [1.0, 1.1], [0.01, 0.01]))
    with pytest.raises(KeyError, match=r"quasistatic lacks column\(s\) \['N2_y_err'\]"):
        tables.quasistatic_mean(frame.drop(columns="N2_y_err"))
    frame.loc[1, "N"] = 2000
    with pytest.raises(ValueError, match=r"^N of law=power3, phi=0\.8=\[1000, 2000\]: one system "
                       r"size per seed mean$"):
        tables.quasistatic_mean(frame)


def test_held_interval_uses_the_dof():
    lo, hi = tables.held_interval([1.0] * 4, [0.1, 0.1, 0.1, np.nan], [np.inf, 1, 2, 1])
    assert hi[:3] - 1.0 == pytest.approx(np.array([1.959964, 12.706205, 4.302653]) * 0.1,
                                         rel=1e-5)
    assert lo[0] == pytest.approx(2.0 - hi[0])
    assert np.isnan(hi[3])
    assert np.isnan(tables.held_interval(1.0, 0.1, np.nan)[1])


def test_fits_hb_held_at_quasistatic_recovers_k_and_m(flow, qs_mean):
    mean = tables.flow_mean(flow)
    fits = flow_fits.fits_hb(mean, qs_mean)
    assert set(fits["yield_source"]) == {"free", "quasistatic"}
    held = fits[fits["yield_source"] == "quasistatic"]
    assert set(held["nearfield"]) == {"none", "ehd"}  # Coulomb friction: free fits only
    assert len(fits[fits["yield_source"] == "free"]) == 3 * len(
        flow.groupby(["law", "nearfield", "mu", "phi"]))
    ok = held[held["reason"] == ""]
    assert len(ok) == len(held)  # three rates (power3, phi = 0.90) do for two parameters
    truth = np.array([true_hb(r.law, r.phi, r.quantity, r.nearfield) for r in
                      ok.itertuples()])
    for i, name in enumerate(("yield", "k", "m")):
        covered = (ok[f"{name}_lo"] <= truth[:, i]) & (truth[:, i] <= ok[f"{name}_hi"])
        assert covered.mean() >= 0.85, (name, covered.mean())
    # the held yield is the quasi-static value, with its own 95% interval and error
    r = row(held, law="power5", nearfield="none", phi=0.8, quantity="-N2")
    q = row(qs_mean, law="power5", phi=0.8)
    assert r["yield"] == -q["N2_y"] and r["yield_stderr"] == q["N2_y_err"]
    assert r["yield_hi"] - r["yield"] == pytest.approx(1.959964 * q["N2_y_err"], rel=1e-5)
    # the quasi-static yield resolves what the rates alone leave open (n = 5, phi = 0.70)
    free = row(fits, law="power5", nearfield="none", phi=0.7, quantity="sigma",
               yield_source="free")
    held_k = row(held, law="power5", nearfield="none", phi=0.7, quantity="sigma")
    assert (held_k["m_hi"] - held_k["m_lo"]) < (free["m_hi"] - free["m_lo"])


def test_held_yield_error_widens_k_and_m(flow, qs_mean):
    mean = tables.flow_mean(flow)
    widths = []
    for factor in (0.0, 1.0, 5.0):
        scaled = qs_mean.copy()
        for column in ("sigma_y_err", "N1_y_err", "N2_y_err"):
            scaled[column] = factor * scaled[column]
        fits = flow_fits.fits_hb(mean, scaled)
        held = fits[(fits["yield_source"] == "quasistatic") & (fits["reason"] == "")]
        widths.append(held[["k_hi", "m_hi"]].to_numpy() - held[["k_lo", "m_lo"]].to_numpy())
        if factor == 0.0:
            assert np.allclose(held["yield_lo"], held["yield"])
    assert np.all(widths[1] > widths[0]) and np.all(widths[2] > widths[1])


def test_fits_hb_without_quasistatic_value(flow, qs_mean):
    mean = tables.flow_mean(flow)
    partial = qs_mean[~((qs_mean["law"] == "power1.5") & np.isclose(qs_mean["phi"], 0.8))]
    fits = flow_fits.fits_hb(mean, partial)
    r = row(fits, law="power1.5", phi=0.8, quantity="N1", yield_source="quasistatic")
    assert np.isnan(r["k"]) and "no quasi-static N1_y" in r["reason"]
    assert row(fits, law="power1.5", phi=0.8, quantity="N1", yield_source="free")["reason"] == ""


def test_fits_hb_rate_G_max(flow, qs_mean):
    mean = tables.flow_mean(flow)
    cut = 0.05
    fits = flow_fits.fits_hb(mean, qs_mean, rate_G_max=cut)
    for r in fits[fits["reason"] == ""].itertuples():
        curve = mean[(mean["law"] == r.law) & (mean["nearfield"] == r.nearfield)
                     & (mean["mu"] == r.mu) & (mean["phi"] == r.phi)]
        # the cut, or widened to the lowest MIN_POINTS rates where it held fewer
        assert r.rate_G_max == cut or (r.rate_G_max > cut and r.n_points == tables.MIN_POINTS)
        fast = curve["rate_G"] > r.rate_G_max
        assert r.n_rate_cut == fast.sum()
        assert r.n_points == (~fast & ~curve["ordered"]).sum()
    assert (fits["rate_G_max"] == cut).any()
    assert fits["n_rate_cut"].sum() > 0
    assert (flow_fits.fits_hb(mean)["n_rate_cut"] == 0).all()
    with pytest.raises(ValueError,
                       match=r"^rate_G_max=-1\.0: must be positive and finite, or None$"):
        flow_fits.fits_hb(mean, rate_G_max=-1.0)


def test_fits_rate_window_per_quantity(flow, qs_mean, statics):
    """A mapping cuts the rates of its quantities only, in the HB and master fits alike."""
    mean = tables.flow_mean(flow)
    cut = 0.05
    fits = flow_fits.fits_hb(mean, qs_mean, rate_G_max={"sigma": cut})
    sigma = fits[fits["quantity"] == "sigma"]
    others = fits[fits["quantity"] != "sigma"]
    assert (sigma["rate_G_max"] >= cut).all() and sigma["n_rate_cut"].sum() > 0
    assert others["rate_G_max"].isna().all() and (others["n_rate_cut"] == 0).all()
    whole = flow_fits.fits_hb(mean, qs_mean, rate_G_max=cut)
    keys = ["law", "nearfield", "mu", "phi", "quantity", "yield_source"]
    both = sigma.merge(whole[whole["quantity"] == "sigma"], on=keys)
    np.testing.assert_array_equal(both["m_x"], both["m_y"])
    hb = flow_fits.fits_hb(mean, qs_mean)
    master = flow_fits.fits_master(mean, hb, statics, qs_mean, rate_G_max={"-N2": cut})
    assert (master[master["quantity"] == "-N2"]["n_rate_cut"] > 0).any()
    assert (master[master["quantity"] != "-N2"]["n_rate_cut"] == 0).all()
    with pytest.raises(ValueError, match=r"^rate_G_max: unknown quantities \['N2'\]; "
                                         r"allowed: sigma, N1, -N2$"):
        flow_fits.fits_hb(mean, rate_G_max={"N2": cut})
    with pytest.raises(ValueError, match=r"^rate_G_max\['N1'\]=0\.0: must be positive"):
        flow_fits.fits_hb(mean, rate_G_max={"N1": 0.0})


def test_fits_nearfield_window_applies_to_the_nearfield_series(flow, qs_mean, statics):
    """nearfield_rate_G_max replaces rate_G_max for the near-field series alone."""
    mean = tables.flow_mean(flow)
    assert set(mean["nearfield"]) > {"none"}
    cut = 0.05
    fits = flow_fits.fits_hb(mean, qs_mean, rate_G_max=cut, nearfield_rate_G_max={})
    plain = fits["nearfield"] == "none"
    assert (fits[plain]["rate_G_max"] >= cut).all() and fits[plain]["n_rate_cut"].sum() > 0
    assert fits[~plain]["rate_G_max"].isna().all() and (fits[~plain]["n_rate_cut"] == 0).all()
    same = flow_fits.fits_hb(mean, qs_mean, rate_G_max=cut, nearfield_rate_G_max=cut)
    pd.testing.assert_frame_equal(same, flow_fits.fits_hb(mean, qs_mean, rate_G_max=cut))
    hb = flow_fits.fits_hb(mean, qs_mean)
    master = flow_fits.fits_master(mean, hb, statics, qs_mean, nearfield_rate_G_max=cut)
    assert (master[master["nearfield"] == "none"]["n_rate_cut"] == 0).all()
    assert (master[master["nearfield"] != "none"]["n_rate_cut"] > 0).any()


def test_fits_hb_window_with_too_few_rates_takes_the_lowest(flow, qs_mean):
    """A window holding fewer than min_points rates of a curve widens to its lowest
    min_points, and the table records the top rate it reached."""
    mean = tables.flow_mean(flow)
    lowest = np.sort(mean["rate_G"].unique())
    fits = flow_fits.fits_hb(mean, qs_mean, rate_G_max=lowest[1])
    for r in fits[fits["reason"] == ""].itertuples():
        curve = mean[(mean["law"] == r.law) & (mean["nearfield"] == r.nearfield)
                     & (mean["mu"] == r.mu) & (mean["phi"] == r.phi)]
        rates = np.sort(curve[~curve["ordered"]]["rate_G"].to_numpy())
        assert r.n_points == tables.MIN_POINTS
        assert r.rate_G_max == rates[tables.MIN_POINTS - 1]
        assert r.n_rate_cut == (curve["rate_G"] > rates[tables.MIN_POINTS - 1]).sum()
    assert len(fits[fits["reason"] == ""]) > 0


def test_fit_pinned_at_a_bound_is_noted():
    """sigma growing as rate^2.5 puts m at its upper bound 2: recorded, values kept."""
    rate = np.logspace(-6, -1, 6)
    sigma = 0.01 + 50.0 * rate**2.5
    curve = pd.DataFrame({
        "law": "power3", "nearfield": "none", "mu": 0.0, "phi": 0.8, "rate_Estar": rate,
        "rate_G": rate / 0.01, "ordered": False, "sigma": sigma, "N1": 0.5 * sigma,
        "N2": -0.1 * sigma, "sigma_err": 0.01 * sigma, "N1_err": 0.005 * sigma,
        "N2_err": 0.001 * sigma,
    })
    fits = flow_fits.fits_hb(curve)
    r = row(fits, quantity="sigma")
    assert r["reason"] == "at bound: m = 2 (upper)" and r["m"] == pytest.approx(2.0)
    assert tables.fit_usable(r["reason"]) and not tables.fit_usable("3 usable points")
    assert tables.fit_usable("") and tables.fit_usable(np.nan)


def test_master_data_uses_quasistatic_yield(statics, flow, qs_mean):
    mean = tables.flow_mean(flow)
    hb = flow_fits.fits_hb(mean, qs_mean)
    data = flow_fits.master_data(mean, hb, statics, "gamma_y", qs_mean)
    zero_rate = data[data["nearfield"].isin(["none", "ehd"])]
    assert (zero_rate["yield_source"] == "quasistatic").all()
    assert (data[data["nearfield"] == "mu"]["yield_source"] == "free").all()
    r = zero_rate[(zero_rate["law"] == "power5") & (zero_rate["phi"] == 0.7)].iloc[0]
    q = row(qs_mean, law="power5", phi=0.7)
    assert r["sigma_y"] == q["sigma_y"] and r["sigma_y_err"] == q["sigma_y_err"]
    assert r["x"] == pytest.approx(r["rate_Estar"] / (q["sigma_y"] / r["G"]) ** 2)
    # without a quasi-static value a curve falls back to its free fit, if that is resolved
    partial = qs_mean[qs_mean["phi"] != 0.8]
    data = flow_fits.master_data(mean, hb, statics, "G", partial)
    fallback = data[(data["law"] == "power1.5") & (data["phi"] == 0.8)]
    assert len(fallback) and (fallback["yield_source"] == "free").all()
    free = row(hb, law="power1.5", nearfield="none", phi=0.8, quantity="sigma",
               yield_source="free")
    assert fallback["sigma_y"].iloc[0] == free["yield"]
    master = flow_fits.fits_master(mean, hb, statics, partial)
    assert row(master, law="power1.5", nearfield="none", scaling="G",
               quantity="sigma")["yield_source"] == "mixed"


def test_fits_master_holds_normal_stress_yields_at_the_quasistatic_mean(statics, flow,
                                                                        qs_mean):
    """N1 and -N2 master fits of quasi-static-normalised curves hold their yield at the
    inverse-variance mean over phi of N1_y / sigma_y (-N2_y / sigma_y), its standard error
    scaled by the Birge ratio where the values scatter beyond their errors, and propagate it
    into k and m: a free offset lands at its bound of 0 wherever the data hardly fix it."""
    mean = tables.flow_mean(flow)
    hb = flow_fits.fits_hb(mean, qs_mean)
    master = flow_fits.fits_master(mean, hb, statics, qs_mean)
    for law in LAWS:
        qs = qs_mean[qs_mean["law"] == law]
        phis = set(mean.loc[(mean["law"] == law) & (mean["nearfield"] == "none"), "phi"])
        qs = qs[qs["phi"].isin(phis)]
        for quantity, column, sign in (("N1", "N1_y", 1.0), ("-N2", "N2_y", -1.0)):
            value = sign * qs[column] / qs["sigma_y"]
            error = np.hypot(qs[f"{column}_err"], value * qs["sigma_y_err"]) / qs["sigma_y"]
            weight = error.to_numpy() ** -2
            expected = np.sum(weight * value) / np.sum(weight)
            birge = np.sqrt(np.sum(weight * (value - expected) ** 2) / (len(value) - 1))
            stderr = np.sum(weight) ** -0.5 * max(1.0, birge)
            # a Birge-scaled error rests on the scatter of the phi values: n - 1 dof
            quantile = stats.t.ppf(0.975, len(value) - 1) if birge > 1 else 1.959964
            for scaling in flow_fits.SCALINGS:
                r = row(master, law=law, nearfield="none", scaling=scaling, quantity=quantity)
                assert r["yield"] == pytest.approx(expected, rel=1e-12), (law, quantity)
                assert r["yield_hi"] - r["yield"] == pytest.approx(quantile * stderr, rel=1e-5)
                assert r["reason"] == ""
    # the held error widens k's interval against the same yield held exactly
    held = row(master, law="power3", nearfield="none", scaling="G", quantity="N1")
    data = flow_fits.master_data(mean, hb, statics, "G", qs_mean)
    data = data[(data["law"] == "power3") & (data["nearfield"] == "none")
                & (data["quantity"] == "N1") & ~data["ordered"].astype(bool)]
    exact = fit_master_curve(data["x"].to_numpy(), data["y"].to_numpy(),
                             data["y_err"].to_numpy(), yield_fixed=held["yield"],
                             scatter=flow_fits.MASTER_SCATTER)
    assert exact.get("k") == pytest.approx(held["k"], rel=1e-9)
    low, high = exact.ci95[exact.names.index("k")]
    assert held["k_hi"] - held["k_lo"] > 1.01 * (high - low)


def test_fits_master_with_quasistatic_yield(statics, flow, qs_mean):
    mean = tables.flow_mean(flow)
    hb = flow_fits.fits_hb(mean, qs_mean)
    master = flow_fits.fits_master(mean, hb, statics, qs_mean)
    assert "yield_source" in master.columns and (master["reason"] == "").all()
    assert set(master["law"]) == set(LAWS)
    for law in LAWS:
        for scaling in flow_fits.SCALINGS:
            for quantity, (offset, _k, m) in MASTER.items():
                r = row(master, law=law, nearfield="none", scaling=scaling, quantity=quantity)
                assert r["yield_source"] == "quasistatic"
                if scaling == "G":
                    assert r["m"] == pytest.approx(m, abs=0.02), (law, quantity)
                    assert r["yield"] == pytest.approx(offset, rel=0.1 if offset > 0.2 else 0.3)
                if quantity == "sigma":
                    assert r["yield"] == 1.0 and np.isnan(r["yield_lo"])
    assert (master[master["nearfield"] == "mu"]["yield_source"] == "free").all()
    cut = flow_fits.fits_master(mean, hb, statics, qs_mean, rate_G_max=0.05)
    both = master.merge(cut, on=["law", "nearfield", "mu", "scaling", "quantity"])
    assert (both["n_points_y"] == both["n_points_x"] - both["n_rate_cut_y"]).all()
    assert both["n_rate_cut_y"].sum() > 0
