"""Campaign tables built from a synthetic campaign with known laws."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from synthetic_campaign import EPS0, G0, GAMMA_Y, LAWS, MASTER, PHI_C, PHIS, RATES, SEEDS, true_G

from analysis import tables
from analysis.errors import InvalidValueError, MissingColumnsError, UnknownLawError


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
    with pytest.raises(UnknownLawError) as info:
        tables.law_exponent(law)
    assert info.value.law == law


def test_require_columns(flow):
    tables.require_columns(flow, tables.FLOW_COLUMNS, "flow")
    with pytest.raises(MissingColumnsError) as info:
        tables.flow_mean(flow.drop(columns=["N2_sem", "ordered"]))
    assert set(info.value.missing) == {"N2_sem", "ordered"}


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
    fits = tables.fits_statics(statics)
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
    assert tables.critical_phi(fits, "power3") == pytest.approx(PHI_C, abs=0.01)
    assert np.isfinite(tables.critical_phi(fits, "piecewise"))


def test_fits_statics_too_few_phi(statics):
    fits = tables.fits_statics(statics[statics["phi"].isin([0.8, 0.9])])
    assert row(fits, law="power3", quantity="G_fixed")["reason"] == ""
    free = row(fits, law="power3", quantity="G_free")
    assert np.isnan(free["exponent"]) and "distinct phi" in free["reason"]


def test_fits_hb(flow):
    fits = tables.fits_hb(tables.flow_mean(flow))
    n_curves = len(flow.groupby(["law", "nearfield", "mu", "phi"]))
    assert len(fits) == 3 * n_curves
    ok = fits[fits["reason"] == ""]
    sigma = ok[ok["quantity"] == "sigma"]
    truth = np.array([GAMMA_Y * true_G(law, phi) * s for law, phi, s in zip(
        sigma["law"], sigma["phi"],
        np.where(sigma["nearfield"] == "ehd", 1.2, 1 + sigma["mu"]), strict=True)])
    covered = (sigma["yield_lo"] <= truth) & (truth <= sigma["yield_hi"])
    assert covered.mean() >= 0.85
    assert sigma["weighted"].all()
    short = fits[(fits["law"] == "power3") & (fits["phi"] == 0.9)]
    assert short["yield"].isna().all() and short["reason"].str.contains("3 usable").all()
    excluded = row(fits, law="power1.5", phi=0.7, quantity="N1")
    assert excluded["n_points"] == len(RATES) - 1 and excluded["n_ordered"] == 1


def test_fits_master(statics, flow):
    mean = tables.flow_mean(flow)
    hb = tables.fits_hb(mean)
    master = tables.fits_master(mean, hb, statics)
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
    data = tables.master_data(mean, tables.fits_hb(mean), statics, "gamma_y")
    r = data[(data["law"] == "power1.5") & (data["quantity"] == "sigma")].iloc[0]
    assert r["x"] == pytest.approx(r["rate_Estar"] / r["gamma_y"] ** 2)
    assert r["gamma_y"] == pytest.approx(GAMMA_Y, rel=0.1)
    assert set(data["quantity"]) == {"sigma", "N1", "-N2"}
    assert (data[data["quantity"] == "-N2"]["y"] > 0).all()
    with pytest.raises(InvalidValueError) as info:
        tables.master_data(mean, tables.fits_hb(mean), statics, "bogus")
    assert info.value.value == "bogus"


def test_empty_master_when_no_yield(statics, flow):
    mean = tables.flow_mean(flow)
    hb = tables.fits_hb(mean)
    hb["yield"] = np.nan
    assert tables.master_data(mean, hb, statics).empty
    assert tables.fits_master(mean, hb, statics).empty


def test_unresolved_yield_stress_leaves_the_curve_out(statics, flow):
    mean = tables.flow_mean(flow)
    hb = tables.fits_hb(mean)
    unresolved = (hb["law"] == "power1.5") & (hb["quantity"] == "sigma")
    hb.loc[unresolved, "yield_lo"] = -hb.loc[unresolved, "yield"]  # interval reaches zero
    data = tables.master_data(mean, hb, statics)
    assert not (data["law"] == "power1.5").any()
    assert (data["law"] != "power1.5").any()
