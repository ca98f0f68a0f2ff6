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
from synthetic_campaign import PHIS

from analysis import plots, tables


@pytest.fixture(scope="module")
def campaign(statics, flow) -> SimpleNamespace:
    mean = tables.flow_mean(flow)
    hb = tables.fits_hb(mean)
    return SimpleNamespace(
        statics=statics,
        flow_mean=mean,
        fits_statics=tables.fits_statics(statics),
        fits_hb=hb,
        fits_master=tables.fits_master(mean, hb, statics),
    )


def fits(ax: Axes) -> int:
    return sum(1 for line in ax.lines if line.get_gid() == "fit")


def experiments(ax: Axes) -> int:
    return sum(1 for line in ax.lines if line.get_gid() == "experiment")


def no_data(ax: Axes) -> bool:
    return any(t.get_text() == "no data" for t in ax.texts)


def render(fig: Figure) -> None:
    """Draw the figure (catches mathtext and layout errors, which appear only when drawn)."""
    fig.savefig(stdio.BytesIO(), format="png", dpi=40)


def test_fig2_modulus(campaign):
    fig = plots.fig2_modulus(campaign.statics, campaign.fits_statics)
    (ax,) = fig.axes
    assert len(ax.containers) == 3 and fits(ax) == 3  # the three power laws
    assert ax.get_yscale() == "log"
    render(fig)


def test_fig3_contacts(campaign):
    fig = plots.fig3_contacts(campaign.statics, campaign.fits_statics)
    assert len(fig.axes) == 2
    for ax in fig.axes:
        assert len(ax.containers) == 4 and fits(ax) == 4  # all four laws


def test_fig4_nearfield(campaign):
    fig = plots.fig4_nearfield(campaign.flow_mean, campaign.fits_hb)
    assert len(fig.axes) == 6
    top, bottom = fig.axes[:3], fig.axes[3:]
    for ax in top:
        assert len(ax.containers) == 2 * len(PHIS)  # with and without EHD at each phi
        assert fits(ax) == 2 * len(PHIS)
    for ax in bottom:
        assert len(ax.containers) == 3  # mu = 0 (none), 0.01, 0.1
        assert ax.get_title() == r"$\phi=0.80$"


def test_fig5_flow_curves(campaign):
    fig = plots.fig5_flow_curves(campaign.flow_mean, campaign.fits_hb)
    assert len(fig.axes) == 9
    rows = np.array(fig.axes).reshape(3, 3)
    for ax in rows.ravel():
        assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    # power1.5: the ordered top rate of phi = 0.70 is an extra (hollow) series
    assert len(rows[0, 0].containers) == len(PHIS) + 1 and fits(rows[0, 0]) == len(PHIS)
    # power3: phi = 0.90 has only three rates, hence no fit
    assert len(rows[1, 0].containers) == len(PHIS) and fits(rows[1, 0]) == len(PHIS) - 1
    assert [ax.get_title() for ax in rows[:, 0]] == ["$n=1.5$", "$n=3$", "$n=5$"]


def test_fig6_master_curves(campaign):
    fig = plots.fig6_master_curves(campaign.flow_mean, campaign.fits_hb, campaign.fits_master,
                                   campaign.statics)
    rows = np.array(fig.axes).reshape(3, 3)
    for ax in rows.ravel():
        assert fits(ax) == 1
    assert [experiments(ax) for ax in rows[0]] == [1, 0, 0]
    assert rows[0, 0].get_xlabel() == r"$\eta_s\dot\gamma/G$"
    render(fig)


def test_fig7_alt_scaling(campaign):
    fig = plots.fig7_alt_scaling(campaign.flow_mean, campaign.fits_hb, campaign.fits_master,
                                 campaign.statics)
    assert len(fig.axes) == 3
    assert all(fits(ax) == 1 and experiments(ax) == 0 for ax in fig.axes)
    assert fig.axes[0].get_xlabel() == r"$\eta_s\dot\gamma/(\gamma_y^2 E^*)$"


def test_figS2_yield_stress(campaign):
    fig = plots.figS2_yield_stress(campaign.fits_hb, campaign.fits_statics)
    (ax,) = fig.axes
    assert len(ax.containers) == 4


def test_missing_N2_points(campaign):
    """N2 missing, or positive everywhere (no positive -N2): -N2 panels say "no data"."""
    mean = campaign.flow_mean.assign(N2=np.nan)
    fig = plots.fig5_flow_curves(mean, tables.fits_hb(mean))
    rows = np.array(fig.axes).reshape(3, 3)
    assert all(no_data(ax) for ax in rows[:, 2])
    assert not any(no_data(ax) for ax in rows[:, 0])
    mean = campaign.flow_mean.assign(N2=1.0)
    hb = tables.fits_hb(mean)
    assert (hb[hb["quantity"] == "-N2"]["reason"] != "").all()
    fig = plots.fig6_master_curves(mean, hb, tables.fits_master(mean, hb, campaign.statics),
                                   campaign.statics)
    rows = np.array(fig.axes).reshape(3, 3)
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
def test_make_figure(campaign, name):
    named = {k: getattr(campaign, k) for k in
             ("statics", "flow_mean", "fits_statics", "fits_hb", "fits_master")}
    assert isinstance(plots.make_figure(name, named), Figure)


@pytest.mark.parametrize(
    "text",
    [*plots.QUANTITY_LABELS.values(), *plots.REDUCED_LABELS.values(),
     *plots.RATE_LABELS.values(), *plots.LAW_LABELS.values(), r"$\phi=0.80$", r"$\mu=0.01$",
     r"$G/E^*$", r"$\langle\epsilon\rangle$", r"$\phi-\phi_c$", r"$\sigma_y/E^*$",
     r"microgels: $1+150x^{0.45}$"],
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
