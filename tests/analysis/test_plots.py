"""Figures: built from the synthetic campaign's tables, rendered, and robust to missing data."""

from __future__ import annotations

import io as stdio
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.mathtext import MathTextParser
from synthetic_campaign import LAWS, PHIS, make_quasistatic

from analysis import flow_fits, plots, statics_fits, tables

TABLES = ("statics", "flow_mean", "fits_statics", "fits_hb", "fits_master")


@pytest.fixture(scope="module")
def campaign(statics, flow) -> SimpleNamespace:
    """The synthetic campaign's tables with its quasi-static yields."""
    mean = tables.flow_mean(flow)
    qs = tables.quasistatic_mean(make_quasistatic())
    hb = flow_fits.fits_hb(mean, qs)
    return SimpleNamespace(
        statics=statics,
        flow_mean=mean,
        fits_statics=statics_fits.fits_statics(statics),
        fits_hb=hb,
        fits_master=flow_fits.fits_master(mean, hb, statics, qs),
        quasistatic_mean=qs,
    )


@pytest.fixture(scope="module")
def legacy(campaign) -> SimpleNamespace:
    """The same campaign without quasi-static runs (free yields only), as old callers pass."""
    hb = flow_fits.fits_hb(campaign.flow_mean)
    return SimpleNamespace(
        statics=campaign.statics,
        flow_mean=campaign.flow_mean,
        fits_statics=campaign.fits_statics,
        fits_hb=hb,
        fits_master=flow_fits.fits_master(campaign.flow_mean, hb, campaign.statics),
    )


def fits(ax: Axes, linestyle: str | None = None) -> int:
    return sum(1 for line in ax.lines if line.get_gid() == "fit"
               and (linestyle is None or line.get_linestyle() == linestyle))


def marks(ax: Axes) -> int:
    return sum(1 for line in ax.lines if line.get_gid() == "quasistatic")


def experiments(ax: Axes) -> int:
    return sum(1 for line in ax.lines if line.get_gid() == "experiment")


def no_data(ax: Axes) -> bool:
    return any(t.get_text() == "no data" for t in ax.texts)


def render(fig: Figure) -> None:
    """Draw the figure (catches mathtext and layout errors, which appear only when drawn)."""
    fig.savefig(stdio.BytesIO(), format="png", dpi=40)


def test_fig2_modulus(campaign):
    """Every law (the piecewise one too), each with the linear-response G and the two
    protocols beside it, and a fit line per law that has one."""
    fig = plots.fig2_modulus(campaign.statics, campaign.fits_statics)
    (ax,) = fig.axes
    laws = set(campaign.statics["law"])
    assert len(laws) == 4
    assert len(ax.containers) == 3 * len(laws)  # G, G_stretch, G_shear
    assert fits(ax) >= 3  # the three power laws at least
    (legend,) = fig.legends  # outside the panel: inside it covered the n = 5 points
    labels = {text.get_text() for text in legend.get_texts()}
    assert {"stretch protocol", "shear protocol", "piecewise"} <= labels
    law_markers = {plots.LAW_STYLES[law]["marker"] for law in laws if law in plots.LAW_STYLES}
    assert not law_markers & {m for m, _ in plots.MODULUS_PROTOCOLS.values()}
    assert ax.get_yscale() == "log"
    render(fig)


def test_fig3_contacts(campaign):
    fig = plots.fig3_contacts(campaign.statics, campaign.fits_statics)
    assert len(fig.axes) == 2
    for ax in fig.axes:
        assert len(ax.containers) == 4 and fits(ax) == 4  # all four laws


def test_fig4_nearfield(campaign):
    fig = plots.fig4_nearfield(campaign.flow_mean, campaign.fits_hb,
                               quasistatic_mean=campaign.quasistatic_mean)
    assert len(fig.axes) == 6
    top, bottom = fig.axes[:3], fig.axes[3:]
    for ax in top:
        assert len(ax.containers) == 2 * len(PHIS)  # with and without EHD at each phi
        assert fits(ax, "--") == 2 * len(PHIS)  # both held at the quasi-static yield
        assert marks(ax) == len(PHIS)  # one quasi-static value per phi, shared
    for ax in bottom:
        assert len(ax.containers) == 3  # mu = 0 (none), 0.01, 0.1
        assert ax.get_title() == r"$\phi=0.80$"
        assert fits(ax, "--") == 1 and fits(ax, "-.") == 2  # mu > 0: free yield
        assert marks(ax) == 1
    titles = [legend.get_title().get_text() for legend in fig.legends]
    assert titles[1] == plots.MU_NOTE and "free yield" in titles[1]


@pytest.mark.parametrize("with_qs", [True, False])
def test_fig5_flow_curves(campaign, legacy, with_qs):
    if with_qs:
        fig = plots.fig5_flow_curves(campaign.flow_mean, campaign.fits_hb,
                                     campaign.quasistatic_mean)
    else:
        fig = plots.fig5_flow_curves(legacy.flow_mean, legacy.fits_hb)
    assert len(fig.axes) == 9
    rows = np.array(fig.axes).reshape(3, 3)
    style = "--" if with_qs else "-."  # held at the quasi-static yield, or free
    for ax in rows.ravel():
        assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
        assert marks(ax) == (len(PHIS) if with_qs else 0)
        assert fits(ax) == fits(ax, style) and not no_data(ax)
    # power1.5: the ordered top rate of phi = 0.70 is an extra (hollow) series
    assert len(rows[0, 0].containers) == len(PHIS) + 1 and fits(rows[0, 0]) == len(PHIS)
    # power3: phi = 0.90 has only three rates: enough for the held fit (k, m), not the free one
    expected = len(PHIS) if with_qs else len(PHIS) - 1
    assert len(rows[1, 0].containers) == len(PHIS) and fits(rows[1, 0]) == expected
    assert [ax.get_title() for ax in rows[:, 0]] == ["$n=1.5$", "$n=3$", "$n=5$"]
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert (plots.QUASISTATIC_LABEL in labels) is with_qs


def test_quasistatic_marks_sit_at_the_yield_values(campaign):
    ax = plots.plot_flow_curve(campaign.flow_mean, campaign.fits_hb, "-N2", "power3",
                               quasistatic_mean=campaign.quasistatic_mean)
    qs = campaign.quasistatic_mean
    expected = sorted(-qs[qs["law"] == "power3"]["N2_y"])
    drawn = sorted(line.get_ydata()[0] for line in ax.lines if line.get_gid() == "quasistatic")
    np.testing.assert_allclose(drawn, expected)


@pytest.mark.parametrize("with_qs", [True, False])
def test_fig6_master_curves(campaign, legacy, with_qs):
    """Every law a row (n = 1.5, 3, 5, piecewise), each with fits and the microgel line."""
    if with_qs:
        fig = plots.fig6_master_curves(campaign.flow_mean, campaign.fits_hb,
                                       campaign.fits_master, campaign.statics,
                                       campaign.quasistatic_mean)
    else:
        fig = plots.fig6_master_curves(legacy.flow_mean, legacy.fits_hb, legacy.fits_master,
                                       legacy.statics)
    rows = np.array(fig.axes).reshape(len(LAWS), 3)
    for ax in rows.ravel():
        assert fits(ax) == 1 and len(ax.containers) >= len(PHIS) - 1 and not no_data(ax)
    for row in rows:
        assert [experiments(ax) for ax in row] == [1, 0, 0]
    source = "quasi-static" if with_qs else "HB fit"
    assert [ax.get_title() for ax in rows[:, 0]] == [
        f"{label}, $\\sigma_y$ {'quasi-static' if with_qs else 'from HB fit'}"
        for label in ("$n=1.5$", "$n=3$", "$n=5$", "piecewise")]
    assert source in rows[3, 2].get_title()
    assert rows[0, 0].get_xlabel() == r"$\eta_s\dot\gamma/G$"


def test_fig7_alt_scaling(campaign):
    fig = plots.fig7_alt_scaling(campaign.flow_mean, campaign.fits_hb, campaign.fits_master,
                                 campaign.statics, quasistatic_mean=campaign.quasistatic_mean)
    assert len(fig.axes) == 3
    assert all(fits(ax) == 1 and experiments(ax) == 0 for ax in fig.axes)
    assert all("quasi-static" in ax.get_title() for ax in fig.axes)
    assert fig.axes[0].get_xlabel() == r"$\eta_s\dot\gamma/(\gamma_y^2 E^*)$"


def test_figS2_yield_stress(campaign, legacy):
    fig = plots.figS2_yield_stress(campaign.fits_hb, campaign.fits_statics,
                                   campaign.quasistatic_mean)
    (ax,) = fig.axes
    assert len(ax.containers) == 2 * len(LAWS)  # quasi-static and free-fit values per law
    hollow = [c for c in ax.containers if c.lines[0].get_markerfacecolor() == "none"]
    assert len(hollow) == len(LAWS)  # the free-fit values
    qs = campaign.quasistatic_mean
    filled = [c for c in ax.containers if c not in hollow]
    np.testing.assert_allclose(sorted(np.concatenate([c.lines[0].get_ydata() for c in filled])),
                               sorted(qs["sigma_y"]))
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"quasi-static", "HB fit, yield free"} <= set(labels)
    fig = plots.figS2_yield_stress(legacy.fits_hb, legacy.fits_statics)
    assert len(fig.axes[0].containers) == len(LAWS)


def test_missing_N2_points(campaign):
    """N2 missing, or positive everywhere (no positive -N2): -N2 panels say "no data"."""
    mean = campaign.flow_mean.assign(N2=np.nan)
    fig = plots.fig5_flow_curves(mean, flow_fits.fits_hb(mean))
    rows = np.array(fig.axes).reshape(3, 3)
    assert all(no_data(ax) for ax in rows[:, 2])
    assert not any(no_data(ax) for ax in rows[:, 0])
    mean = campaign.flow_mean.assign(N2=1.0)
    hb = flow_fits.fits_hb(mean)
    assert (hb[hb["quantity"] == "-N2"]["reason"] != "").all()
    fig = plots.fig6_master_curves(mean, hb, flow_fits.fits_master(mean, hb, campaign.statics),
                                   campaign.statics)
    rows = np.array(fig.axes).reshape(len(LAWS), 3)
    assert all(no_data(ax) for ax in rows[:, 2])
    assert not any(no_data(ax) for ax in rows[:, 1])


def test_empty_tables_still_give_figures(campaign):
    empty_flow = campaign.flow_mean.iloc[0:0]
    empty_hb = campaign.fits_hb.iloc[0:0]
    empty_statics = campaign.statics.iloc[0:0]
    figures = [
        plots.fig2_modulus(empty_statics, campaign.fits_statics.iloc[0:0]),
        plots.fig4_nearfield(empty_flow, empty_hb),
        plots.fig5_flow_curves(empty_flow, empty_hb),
        plots.fig6_master_curves(empty_flow, empty_hb, campaign.fits_master.iloc[0:0],
                                 empty_statics),
        plots.figS2_yield_stress(empty_hb, campaign.fits_statics.iloc[0:0]),
    ]
    for fig in figures:
        assert all(no_data(ax) for ax in fig.axes)
    render(figures[1])


def test_fig4_without_friction_runs(campaign):
    mean = campaign.flow_mean[campaign.flow_mean["nearfield"] != "mu"]
    fig = plots.fig4_nearfield(mean, campaign.fits_hb)
    assert all(no_data(ax) for ax in fig.axes[3:])
    assert not any(no_data(ax) for ax in fig.axes[:3])


def test_panel_takes_and_returns_axes(campaign):
    fig = Figure()
    ax = fig.subplots()
    out = plots.plot_flow_curve(campaign.flow_mean, campaign.fits_hb, "N1", "power5", ax=ax)
    assert out is ax and len(ax.containers) == len(PHIS)
    new = plots.plot_modulus(campaign.statics)
    assert isinstance(new, Axes) and new.figure is not fig


@pytest.mark.parametrize("name", sorted(plots.FIGURES))
@pytest.mark.parametrize("with_qs", [True, False])
def test_make_figure(campaign, legacy, name, with_qs):
    """Every figure renders with the quasi-static table and without it (old callers), and no
    panel says "no data" when the campaign has the data."""
    if with_qs:
        named = {k: getattr(campaign, k) for k in (*TABLES, "quasistatic_mean")}
    else:
        named = {k: getattr(legacy, k) for k in TABLES}
    fig = plots.make_figure(name, named)
    assert isinstance(fig, Figure)
    assert not any(no_data(ax) for ax in fig.axes)
    render(fig)


@pytest.mark.parametrize(
    "text",
    [*plots.QUANTITY_LABELS.values(), *plots.REDUCED_LABELS.values(),
     *plots.RATE_LABELS.values(), *plots.LAW_LABELS.values(), r"$\phi=0.80$", r"$\mu=0.01$",
     r"$G/E^*$", r"$\langle\epsilon\rangle$", r"$\phi-\phi_c$", r"$\sigma_y/E^*$",
     r"microgels: $1+150x^{0.45}$", *plots.FIT_LABELS.values(), plots.QUASISTATIC_LABEL,
     plots.MU_NOTE, *plots._SOURCE_TITLES.values()],
)
def test_labels_are_valid_mathtext(text):
    """Every label parses (figures are only rendered in a few tests, to keep them fast)."""
    if "$" in text:
        MathTextParser("agg").parse(text)


def test_make_figure_errors(campaign):
    with pytest.raises(KeyError):
        plots.make_figure("fig99", {})
    with pytest.raises(KeyError):
        plots.make_figure("fig2_modulus", {"statics": pd.DataFrame()})


def test_figures_from_csv_tables(campaign, tmp_path):
    """The workflow reads the tables back from CSV (an empty reason becomes NaN)."""
    from analysis.io import read_table, write_table

    named = {}
    for name in (*TABLES, "quasistatic_mean"):
        write_table(getattr(campaign, name), tmp_path / f"{name}.csv")
        named[name] = read_table(tmp_path / f"{name}.csv")
    assert named["fits_hb"]["reason"].isna().any()
    fig = plots.make_figure("fig5_flow_curves", named)
    assert fits(fig.axes[0], "--") == len(PHIS) and marks(fig.axes[0]) == len(PHIS)
    fig = plots.make_figure("figS2_yield_stress", named)
    assert len(fig.axes[0].containers) == 2 * len(LAWS)


def test_fit_lines_stay_inside_the_fitted_rates(campaign):
    """With rate_G_max, an HB line ends at the curve's highest fitted rate (no extrapolation
    into the saturated rates)."""
    mean, qs_mean = campaign.flow_mean, campaign.quasistatic_mean
    curve = mean[(mean["law"] == "power3") & (mean["nearfield"] == "none")
                 & (mean["phi"] == 0.8)]
    limit = float(np.sort(curve["rate_G"])[-2])
    fits = flow_fits.fits_hb(mean, qs_mean, rate_G_max=limit)
    # curves with fewer than four rates below the limit take their four lowest
    assert (fits["rate_G_max"] >= limit * (1 - 1e-12)).all()
    fit = fits[(fits["law"] == "power3") & (fits["nearfield"] == "none") & (fits["phi"] == 0.8)
               & (fits["quantity"] == "sigma") & (fits["yield_source"] == "quasistatic")]
    ax = Figure().subplots()
    plots._draw_curve(ax, curve, "sigma", fit.iloc[0], {"color": "k", "marker": "o"}, None)
    lines = [line for line in ax.get_lines() if line.get_linestyle() == "--"]
    assert len(lines) == 1
    top = curve["rate_Estar"][curve["rate_G"] <= limit * (1 + 1e-9)].max()
    assert np.max(lines[0].get_xdata()) == pytest.approx(top)
    assert top < curve["rate_Estar"].max()
