"""Figures of the paper from the campaign tables (see :mod:`analysis.tables`).

Conventions: one colour and one marker per volume fraction (viridis over the phi present) in
the flow and master curves, a fixed one per force law (:data:`LAW_STYLES`) in the statics and
yield-stress figures. Points are seed means; their error bars are one standard deviation over
the seeds (ddof=1, the ``_std`` columns; no bar for a single seed) in the statics and
flow-curve figures (Figs. 2-5), the standard error of the seed mean combined with that of
sigma_y (``y_err`` of :func:`analysis.flow_fits.master_data`) in the master curves (Figs. 6, 7),
and 95% intervals in the yield-stress figure (Fig. S2); on log axes a lower bar that would
reach zero ends at 5% of its point's value, and points that are not positive are not drawn.
Fitted curves (gid ``"fit"``)
dashed, or dash-dotted for a Herschel-Bulkley fit whose yield is free where a quasi-static one
could not be used, the experimental microgel master curve solid grey (gid ``"experiment"``),
log axes for flow curves. The quasi-static (zero-rate) value of a flow curve is a hollow star
at the left of the curve joined to its lowest rate by a dotted line, in the curve's colour
(gid ``"quasistatic"``). Points of runs that ordered are drawn hollow: they are excluded from
the fits. Units: R = 1, E* = 1, eta_s = 1.

Panel functions take ``ax=None`` (a new figure is made) and return the axes; ``fig*`` functions
build a whole figure and return the :class:`matplotlib.figure.Figure`. Figures are made with
:class:`matplotlib.figure.Figure` directly (no pyplot state, rendered by the Agg backend when
saved with :func:`analysis.io.save_figure`). Missing data (a law, a quantity without positive
values) leave a panel with the text "no data" instead of failing.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib
import numpy as np
import pandas as pd
from matplotlib import ticker
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from analysis import flow_fits, statics_fits
from analysis import tables as tbl
from analysis.figure_names import FIGURE_NAMES
from analysis.fits import EXPERIMENTAL_MICROGEL, experimental_master_curve

MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">")
QUANTITY_LABELS = {"sigma": r"$\sigma/E^*$", "N1": r"$N_1/E^*$", "-N2": r"$-N_2/E^*$"}
REDUCED_LABELS = {"sigma": r"$\sigma/\sigma_y$", "N1": r"$N_1/\sigma_y$",
                  "-N2": r"$-N_2/\sigma_y$"}
RATE_LABELS = {
    "Estar": r"$\eta_s\dot\gamma/E^*$",
    "G": r"$\eta_s\dot\gamma/G$",
    "gamma_y": r"$\eta_s\dot\gamma/(\gamma_y^2 E^*)$",
}
LAW_LABELS = {"power1.5": r"$n=1.5$", "power3": r"$n=3$", "power5": r"$n=5$",
              "piecewise": "piecewise"}
PANEL_SIZE = (3.2, 2.6)
#: Line style of a Herschel-Bulkley fit by ``yield_source``.
FIT_STYLES = {"quasistatic": "--", "free": "-."}
FIT_LABELS = {"quasistatic": "HB fit, yield quasi-static", "free": "HB fit, yield free"}
QUASISTATIC_LABEL = "quasi-static (zero rate)"
#: The quasi-static marker sits this factor below a curve's lowest rate.
QUASISTATIC_OFFSET = 10**-0.6


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------


def _axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    return Figure(figsize=PANEL_SIZE, layout="constrained").subplots()


def _grid(nrows: int, ncols: int) -> tuple[Figure, np.ndarray]:
    fig = Figure(figsize=(PANEL_SIZE[0] * ncols, PANEL_SIZE[1] * nrows), layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False)


def phi_styles(phis: Sequence[float]) -> dict[float, dict[str, Any]]:
    """Colour and marker of each volume fraction (sorted, viridis, markers in order)."""
    values = sorted({float(p) for p in phis})
    cmap = matplotlib.colormaps["viridis"]
    styles = {}
    for i, phi in enumerate(values):
        frac = 0.5 if len(values) == 1 else i / (len(values) - 1)
        styles[phi] = {"color": cmap(0.9 * frac), "marker": MARKERS[i % len(MARKERS)]}
    return styles


def _series_styles(keys: Sequence[Any], cmap: str = "plasma") -> dict[Any, dict[str, Any]]:
    colors = matplotlib.colormaps[cmap]
    out = {}
    for i, key in enumerate(keys):
        frac = 0.5 if len(keys) == 1 else i / (len(keys) - 1)
        out[key] = {"color": colors(0.85 * frac), "marker": MARKERS[i % len(MARKERS)]}
    return out


#: Fixed colour and marker of each force law, the same in every figure.
LAW_STYLES: Mapping[str, dict[str, Any]] = {
    "power1.5": {"color": "tab:blue", "marker": "o"},
    "power3": {"color": "tab:orange", "marker": "s"},
    "power5": {"color": "tab:green", "marker": "^"},
    "piecewise": {"color": "tab:red", "marker": "D"},
}


def _law_order(laws: Any) -> list[str]:
    """Power laws by increasing n, then the piecewise law, then anything else."""
    def key(law: str) -> tuple[int, float, str]:
        n = tbl.law_exponent(law) if (law == "piecewise" or law.startswith("power")) else None
        return (0, n, law) if n is not None else (1 if law == "piecewise" else 2, 0.0, law)
    return sorted({str(v) for v in laws}, key=key)


def _law_styles(laws: Sequence[str]) -> dict[str, dict[str, Any]]:
    fallback = _series_styles(list(laws), "tab10")
    return {law: dict(LAW_STYLES.get(law, fallback[law])) for law in laws}


def _power_laws(laws: Any) -> list[str]:
    found = []
    for law in sorted({str(v) for v in laws}):
        n = tbl.law_exponent(law)
        if n is not None:
            found.append((n, law))
    return [law for _, law in sorted(found)]


def _errorbar(ax: Axes, x: Any, y: Any, yerr: Any = None, log: bool = True,
              hollow: bool = False, **style: Any) -> Any:
    """Error bars of the finite (and, on log axes, positive) points; None if there are none."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    err = np.zeros_like(y) if yerr is None else np.nan_to_num(np.asarray(yerr, dtype=float))
    keep = np.isfinite(x) & np.isfinite(y)
    if log:
        keep &= (x > 0) & (y > 0)
    if not np.any(keep):
        return None
    x, y, err = x[keep], y[keep], np.abs(err[keep])
    lower = np.minimum(err, 0.95 * y) if log else err
    color = style.pop("color", None)
    face = "none" if hollow else color
    return ax.errorbar(x, y, yerr=np.vstack((lower, err)), linestyle="none", color=color,
                       markerfacecolor=face, markeredgecolor=color, capsize=2, markersize=4,
                       **style)


def _fit_line(ax: Axes, x: np.ndarray, y: np.ndarray, log: bool = True,
              linestyle: str = "--", **style: Any) -> Any:
    keep = np.isfinite(x) & np.isfinite(y)
    if log:
        keep &= (x > 0) & (y > 0)
    if not np.any(keep):
        return None
    (line,) = ax.plot(x[keep], y[keep], linestyle=linestyle, linewidth=1.0, gid="fit", **style)
    return line


def _mark_quasistatic(ax: Axes, rate_min: float, value: float, color: Any) -> Any:
    """Hollow star at (rate_min * QUASISTATIC_OFFSET, value), dotted to (rate_min, value)."""
    if not (np.isfinite(rate_min) and rate_min > 0 and np.isfinite(value) and value > 0):
        return None
    left = rate_min * QUASISTATIC_OFFSET
    (line,) = ax.plot([left, rate_min], [value, value], linestyle=":", linewidth=1.0,
                      color=color, marker="*", markevery=[0], markersize=7,
                      markerfacecolor="none", markeredgecolor=color, gid="quasistatic")
    return line


def _key_handles(axes: Sequence[Axes]) -> list[Line2D]:
    """Legend keys (black) for the fit styles and quasi-static marks drawn in ``axes``."""
    drawn_styles = {line.get_linestyle() for ax in axes for line in ax.lines
                    if line.get_gid() == "fit"}
    handles = []
    for source, linestyle in FIT_STYLES.items():
        if linestyle in drawn_styles:
            handles.append(Line2D([], [], color="k", linestyle=linestyle, linewidth=1.0,
                                  label=FIT_LABELS[source]))
    if any(line.get_gid() == "quasistatic" for ax in axes for line in ax.lines):
        handles.append(Line2D([], [], color="k", linestyle=":", linewidth=1.0, marker="*",
                              markerfacecolor="none", markersize=7, label=QUASISTATIC_LABEL))
    return handles


def _no_data(ax: Axes) -> None:
    if not ax.lines and not ax.containers and not ax.collections:
        ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center",
                color="0.5")


def _legend(ax: Axes, **kwargs: Any) -> None:
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, fontsize="x-small", frameon=False, **kwargs)


def _figure_legend(fig: Figure, ax: Axes, loc: str = "outside right upper",
                   extra: Sequence[Any] = (), title: str | None = None) -> None:
    """Legend of ``ax``'s labelled artists, then ``extra`` handles, outside the panels."""
    handles, labels = ax.get_legend_handles_labels()
    handles = list(handles) + list(extra)
    labels = list(labels) + [h.get_label() for h in extra]
    if handles:
        fig.legend(handles, labels, loc=loc, fontsize="x-small", frameon=False, title=title,
                   title_fontsize="x-small", alignment="left")


def _row(frame: pd.DataFrame | None, **where: Any) -> pd.Series | None:
    """The single row of ``frame`` matching ``where`` with a successful fit, or None."""
    if frame is None or frame.empty:
        return None
    mask = np.ones(len(frame), dtype=bool)
    for column, value in where.items():
        if column not in frame.columns:
            return None
        if isinstance(value, float):
            mask &= np.isclose(frame[column].to_numpy(dtype=float), value)
        else:
            mask &= (frame[column] == value).to_numpy()
    hits = frame[mask]
    if "reason" in hits.columns:
        hits = hits[[tbl.fit_usable(r) for r in hits["reason"]]]
    return hits.iloc[0] if len(hits) else None


def _hb_fit(fits_hb: pd.DataFrame | None, **where: Any) -> pd.Series | None:
    """The Herschel-Bulkley fit of a curve to draw: the one with its yield held at the
    quasi-static value where it is usable, else the free one (tables without
    ``yield_source`` hold free fits only)."""
    if fits_hb is None or "yield_source" not in fits_hb.columns:
        return _row(fits_hb, **where)
    for source in ("quasistatic", "free"):
        fit = _row(fits_hb, yield_source=source, **where)
        if fit is not None:
            return fit
    return None


def _quasistatic_value(quasistatic_mean: pd.DataFrame | None, law: str, phi: float,
                       quantity: str) -> float:
    """Quasi-static sigma_y, N1_y or -N2_y of (law, phi); NaN if unknown."""
    if quasistatic_mean is None or quasistatic_mean.empty:
        return float("nan")
    column, sign = tbl.QUASISTATIC_YIELD[quantity]
    hit = quasistatic_mean[(quasistatic_mean["law"] == law) & np.isclose(
        quasistatic_mean["phi"].to_numpy(dtype=float), phi)]
    return sign * float(hit[column].iloc[0]) if len(hit) else float("nan")


def _phi_curve(row: pd.Series, phi: np.ndarray) -> np.ndarray:
    """Curve of a :func:`analysis.statics_fits.fits_statics` row at ``phi``."""
    t = np.clip(phi - float(row["phi_c"]), 0.0, None)
    zc = float(row["Z_c"]) if np.isfinite(row.get("Z_c", np.nan)) else 0.0
    return zc + float(row["prefactor"]) * t ** float(row["exponent"])


def _hb_curve(row: pd.Series, x: np.ndarray) -> np.ndarray:
    """Curve yield + k x^m of a fits_hb / fits_master row."""
    return float(row["yield"]) + float(row["k"]) * x ** float(row["m"])


def _span(x: np.ndarray, log: bool = True, n: int = 100) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x) & ((x > 0) if log else True)]
    if x.size == 0:
        return x
    if log:
        return np.logspace(np.log10(x.min()), np.log10(x.max()), n)
    return np.linspace(x.min(), x.max(), n)


# --------------------------------------------------------------------------------------------
# Statics
# --------------------------------------------------------------------------------------------


#: The cross-checks of the linear-response G in fig. 2: the statics protocols, marker and
#: legend text (grey entries: the marker says the protocol, the colour the law).
MODULUS_PROTOCOLS = {
    "G_stretch": ("+", "stretch protocol"),
    "G_shear": ("x", "shear protocol"),
}


def plot_modulus(statics: pd.DataFrame, fits_statics: pd.DataFrame | None = None,
                 ax: Axes | None = None, laws: Sequence[str] | None = None) -> Axes:
    """G versus phi (mean +- standard deviation over seeds), one colour per law (power laws by
    exponent, then the others), with the G fit dashed: the linear-response G (filled) and,
    beside it, the stretch and shear protocols' moduli (open, shifted in phi for legibility).

    The fit drawn is ``G_fixed`` (exponent n - 1/2) where it succeeded, else ``G_free``.
    """
    ax = _axes(ax)
    means = tbl.statics_mean(statics) if len(statics) else pd.DataFrame()
    if laws is None:
        found = sorted({str(v) for v in means["law"]}) if len(means) else []
        power = _power_laws(found)
        laws = [*power, *(law for law in found if law not in power)]
    styles = _law_styles(list(laws))
    shift = 0.004
    for law in laws:
        data = means[means["law"] == law]
        if data.empty:
            continue
        style = styles[law]
        _errorbar(ax, data["phi"], data["G"], data["G_std"], label=LAW_LABELS.get(law, law),
                  **style)
        for k, (column, (marker, _)) in enumerate(MODULUS_PROTOCOLS.items(), start=1):
            if column in data:
                _errorbar(ax, data["phi"] + k * shift, data[column], data[f"{column}_std"],
                          hollow=True, **{**style, "marker": marker})
        fit = _row(fits_statics, law=law, quantity="G_fixed")
        if fit is None:
            fit = _row(fits_statics, law=law, quantity="G_free")
        if fit is not None:
            phi = _span(data["phi"], log=False)
            _fit_line(ax, phi, _phi_curve(fit, phi), color=style["color"])
    if laws and any(column in means for column in MODULUS_PROTOCOLS):
        for marker, text in MODULUS_PROTOCOLS.values():
            ax.plot([], [], linestyle="none", marker=marker, color="0.4",
                    markerfacecolor="none", label=text)
    ax.set_yscale("log")
    ax.set_xlabel(r"$\phi$")
    ax.set_ylabel(r"$G/E^*$")
    _legend(ax)
    _no_data(ax)
    return ax


def plot_contacts(statics: pd.DataFrame, fits_statics: pd.DataFrame | None = None,
                  ax: Axes | None = None, column: str = "Z_no_rattlers",
                  quantity: str = "Z_iso") -> Axes:
    """Z (without rattlers by default) versus phi per law (mean +- standard deviation over
    seeds), with the Z fit dashed (Z_c held at 6 by default)."""
    return _plot_static(statics, fits_statics, ax, column, quantity,
                        r"$Z$" if column == "Z" else r"$Z$ (no rattlers)")


def plot_overlap(statics: pd.DataFrame, fits_statics: pd.DataFrame | None = None,
                 ax: Axes | None = None) -> Axes:
    """Mean overlap eps versus phi per law (mean +- standard deviation over seeds), with the
    linear fit dashed."""
    return _plot_static(statics, fits_statics, ax, "eps_mean", "eps", r"$\langle\epsilon\rangle$")


def _plot_static(statics: pd.DataFrame, fits_statics: pd.DataFrame | None, ax: Axes | None,
                 column: str, quantity: str, ylabel: str) -> Axes:
    ax = _axes(ax)
    means = tbl.statics_mean(statics) if len(statics) else pd.DataFrame()
    laws = _law_order(means["law"]) if len(means) else []
    styles = _law_styles(laws)
    for law in laws:
        data = means[means["law"] == law]
        style = styles[law]
        _errorbar(ax, data["phi"], data[column], data[f"{column}_std"], log=False,
                  label=LAW_LABELS.get(law, law), **style)
        fit = _row(fits_statics, law=law, quantity=quantity)
        if fit is not None:
            phi = _span(data["phi"], log=False)
            _fit_line(ax, phi, _phi_curve(fit, phi), log=False, color=style["color"])
    ax.set_xlabel(r"$\phi$")
    ax.set_ylabel(ylabel)
    _legend(ax)
    _no_data(ax)
    return ax


def fig2_modulus(statics: pd.DataFrame, fits_statics: pd.DataFrame) -> Figure:
    """Paper Fig. 2: G versus phi for every law, the linear-response G with its fits and the
    statics protocols beside it (one panel); error bars one standard deviation over seeds."""
    fig, axes = _grid(1, 1)
    ax = axes[0, 0]
    plot_modulus(statics, fits_statics, ax=ax)
    if ax.get_legend() is not None:  # four laws and two protocols cover the data inside
        ax.get_legend().remove()
        fig.set_figwidth(1.5 * fig.get_figwidth())
        _figure_legend(fig, ax)
    return fig


def fig3_contacts(statics: pd.DataFrame, fits_statics: pd.DataFrame) -> Figure:
    """Paper Fig. 3: Z and eps versus phi for each law, with the fits (two panels); error
    bars one standard deviation over seeds."""
    fig, axes = _grid(1, 2)
    plot_contacts(statics, fits_statics, ax=axes[0, 0])
    plot_overlap(statics, fits_statics, ax=axes[0, 1])
    return fig


# --------------------------------------------------------------------------------------------
# Flow curves
# --------------------------------------------------------------------------------------------


def _curve_rows(flow_mean: pd.DataFrame, law: str, nearfield: str, mu: float | None,
                phi: float | None = None) -> pd.DataFrame:
    mask = (flow_mean["law"] == law) & (flow_mean["nearfield"] == nearfield)
    if mu is not None:
        mask &= np.isclose(flow_mean["mu"].to_numpy(dtype=float), mu)
    if phi is not None:
        mask &= np.isclose(flow_mean["phi"].to_numpy(dtype=float), phi)
    return flow_mean[mask].sort_values("rate_Estar")


def _fitted(data: pd.DataFrame, fit: pd.Series | None) -> np.ndarray:
    """Mask of the points inside a fit's rate range (``rate_G_max`` of the fit tables): a fit
    line is drawn where it was fitted, not extrapolated into the saturated high rates."""
    keep = np.ones(len(data), dtype=bool)
    limit = float(fit.get("rate_G_max", np.nan)) if fit is not None else np.nan
    if np.isfinite(limit) and "rate_G" in data.columns:
        keep = data["rate_G"].to_numpy(dtype=float) <= limit * (1 + 1e-9)
    return keep


def _draw_curve(ax: Axes, data: pd.DataFrame, quantity: str, fit: pd.Series | None,
                style: dict[str, Any], label: str | None, hollow_all: bool = False,
                quasistatic: float = float("nan")) -> None:
    """Seed-mean points of one curve (ordered rates hollow), its HB fit (dashed when its
    yield is the quasi-static one, dash-dotted when free) and its quasi-static value."""
    values = tbl.quantity_values(data, quantity)
    std = tbl.quantity_values(data, quantity, "_std")
    ordered = data["ordered"].astype(bool).to_numpy()
    plain = ~ordered
    drawn = _errorbar(ax, data["rate_Estar"][plain], values[plain], std[plain],
                      hollow=hollow_all, label=label, **dict(style))
    if ordered.any():
        drawn = _errorbar(ax, data["rate_Estar"][ordered], values[ordered], std[ordered],
                          hollow=True, **dict(style)) or drawn
    if fit is not None and drawn is not None:
        rate = _span(data["rate_Estar"][_fitted(data, fit)])
        source = str(fit.get("yield_source", "quasistatic"))
        curve = _hb_curve(fit, rate)
        # a normal-stress difference held at a zero-rate value of the other sign crosses zero:
        # on a log axis the line would dive out of the panel, so it stops at half the
        # smallest point of its curve
        positive = values[np.isfinite(values) & (values > 0)]
        if positive.size:
            curve = np.where(curve >= 0.5 * positive.min(), curve, np.nan)
        _fit_line(ax, rate, curve, color=style["color"], linestyle=FIT_STYLES.get(source, "--"))
    if drawn is not None:
        rates = data["rate_Estar"].to_numpy(dtype=float)
        rates = rates[np.isfinite(rates) & (rates > 0)]
        if rates.size:
            _mark_quasistatic(ax, float(rates.min()), quasistatic, style["color"])


def plot_flow_curve(flow_mean: pd.DataFrame, fits_hb: pd.DataFrame | None, quantity: str,
                    law: str, nearfield: str = "none", mu: float | None = None,
                    ax: Axes | None = None, hollow: bool = False, label_suffix: str = "",
                    phis: Sequence[float] | None = None, mark_empty: bool = True,
                    quasistatic_mean: pd.DataFrame | None = None) -> Axes:
    """One quantity (sigma, N1 or -N2) versus eta_s gdot / E*, one series per phi, with HB fits.

    Points are the seed means of ``flow_mean`` with error bars of one standard deviation over
    the seeds (``_std``; the fits are weighted by the standard errors ``_err`` instead).

    Parameters
    ----------
    flow_mean
        :func:`analysis.tables.flow_mean`.
    fits_hb
        :func:`analysis.flow_fits.fits_hb`, or None. The fit drawn is the one with the yield
        held at the quasi-static value where it is usable (dashed), else the free one
        (dash-dotted).
    quantity
        ``"sigma"``, ``"N1"`` or ``"-N2"``.
    law, nearfield, mu
        Which curves (mu=None: any).
    hollow
        Draw every marker hollow (to overlay a second series on the same axes).
    label_suffix
        Appended to each legend label.
    phis
        Volume fractions shown (default: all present). Colours are fixed by all phi present.
    mark_empty
        Write "no data" on an axes left empty (set False when more series follow).
    quasistatic_mean
        :func:`analysis.tables.quasistatic_mean`: the quasi-static value of each (law, phi)
        is marked at the left of its curve, for curves whose near-field drag vanishes at
        zero rate. None: no marks.
    """
    ax = _axes(ax)
    data_all = _curve_rows(flow_mean, law, nearfield, mu)
    styles = phi_styles(flow_mean["phi"]) if len(flow_mean) else {}
    shown = sorted(data_all["phi"].unique()) if phis is None else list(phis)
    for phi in shown:
        data = data_all[np.isclose(data_all["phi"].to_numpy(dtype=float), phi)]
        if data.empty:
            continue
        fit = _hb_fit(fits_hb, law=law, nearfield=nearfield, phi=float(phi),
                      quantity=quantity, **({} if mu is None else {"mu": float(mu)}))
        style = styles.get(float(phi), {"color": "k", "marker": "o"})
        applies = tbl.zero_rate_limit_applies(nearfield, 0.0 if mu is None else float(mu))
        quasistatic = _quasistatic_value(quasistatic_mean, law, float(phi), quantity) if (
            applies) else float("nan")
        _draw_curve(ax, data, quantity, fit, style, rf"$\phi={phi:.2f}${label_suffix}",
                    hollow_all=hollow, quasistatic=quasistatic)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(RATE_LABELS["Estar"])
    ax.set_ylabel(QUANTITY_LABELS[quantity])
    if mark_empty:
        _no_data(ax)
    return ax


#: Legend title of the sliding-friction panels of Fig. 4.
MU_NOTE = ("sliding friction: fits of $\\mu>0$\nhave a free yield (Coulomb\nfriction does "
           "not vanish\nat zero rate)")


def fig4_nearfield(flow_mean: pd.DataFrame, fits_hb: pd.DataFrame | None = None,
                   law: str = "piecewise", phi_mu: float = 0.80,
                   quasistatic_mean: pd.DataFrame | None = None) -> Figure:
    """Paper Fig. 4: near-field drag on and off for the piecewise law (2 x 3 panels).

    Top row: sigma, N1, -N2 versus eta_s gdot/E* at each phi without near-field drag (filled)
    and with EHD drag (hollow); both vanish at zero rate, so both share the quasi-static value
    of (law, phi), marked once, and their fits hold it where they can. Bottom row: at the phi
    closest to ``phi_mu`` among the sliding-friction runs, one series per mu (mu = 0 is the
    run without near-field drag); Coulomb friction persists at zero rate, so the fits of
    mu > 0 keep a free yield (said in the legend title). Error bars: one standard deviation
    over seeds.
    """
    fig, axes = _grid(2, 3)
    for j, quantity in enumerate(tbl.FLOW_QUANTITIES):
        ax = axes[0, j]
        plot_flow_curve(flow_mean, fits_hb, quantity, law, "none", ax=ax,
                        label_suffix=", none", mark_empty=False,
                        quasistatic_mean=quasistatic_mean)
        plot_flow_curve(flow_mean, fits_hb, quantity, law, "ehd", ax=ax, hollow=True,
                        label_suffix=", EHD", mark_empty=False)
        _no_data(ax)
        _plot_mu_series(flow_mean, fits_hb, quantity, law, phi_mu, axes[1, j],
                        quasistatic_mean)
    _figure_legend(fig, axes[0, 0], "outside right upper", _key_handles(axes[0]))
    has_mu = bool(len(flow_mean)) and bool(((flow_mean["law"] == law)
                                            & (flow_mean["nearfield"] == "mu")).any())
    _figure_legend(fig, axes[1, 0], "outside right lower", _key_handles(axes[1]),
                   title=MU_NOTE if has_mu else None)
    return fig


def _plot_mu_series(flow_mean: pd.DataFrame, fits_hb: pd.DataFrame | None, quantity: str,
                    law: str, phi_mu: float, ax: Axes,
                    quasistatic_mean: pd.DataFrame | None = None) -> None:
    friction = flow_mean[(flow_mean["law"] == law) & (flow_mean["nearfield"] == "mu")]
    if len(friction):
        phis = friction["phi"].to_numpy(dtype=float)
        phi = float(phis[np.argmin(np.abs(phis - phi_mu))])
        mus = sorted(friction["mu"].unique())
        series: list[tuple[str, float]] = [("none", 0.0)] + [("mu", float(m)) for m in mus]
        styles = _series_styles([m for _, m in series])
        for nearfield, mu in series:
            data = _curve_rows(flow_mean, law, nearfield, mu if nearfield == "mu" else None, phi)
            if data.empty:
                continue
            fit = _hb_fit(fits_hb, law=law, nearfield=nearfield, mu=mu, phi=phi,
                          quantity=quantity)
            quasistatic = _quasistatic_value(quasistatic_mean, law, phi, quantity) if (
                tbl.zero_rate_limit_applies(nearfield, mu)) else float("nan")
            _draw_curve(ax, data, quantity, fit, styles[mu], rf"$\mu={mu:g}$",
                        quasistatic=quasistatic)
        ax.set_title(rf"$\phi={phi:.2f}$", fontsize="small")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(RATE_LABELS["Estar"])
    ax.set_ylabel(QUANTITY_LABELS[quantity])
    _no_data(ax)


def fig5_flow_curves(flow_mean: pd.DataFrame, fits_hb: pd.DataFrame | None = None,
                     quasistatic_mean: pd.DataFrame | None = None) -> Figure:
    """Paper Fig. 5: sigma, N1, -N2 versus eta_s gdot/E* with HB fits.

    One row per power law present (n = 1.5, 3, 5), columns sigma, N1, -N2; nearfield "none".
    With ``quasistatic_mean``, each curve's quasi-static value is marked at its left; the fits
    drawn hold the yield at it where they can (see :func:`plot_flow_curve`). Error bars: one
    standard deviation over seeds.
    """
    laws = _power_laws(flow_mean["law"]) if len(flow_mean) else []
    fig, axes = _grid(max(len(laws), 1), 3)
    for i, law in enumerate(laws or [None]):
        for j, quantity in enumerate(tbl.FLOW_QUANTITIES):
            ax = axes[i, j]
            if law is None:
                _no_data(ax)
                continue
            plot_flow_curve(flow_mean, fits_hb, quantity, law, "none", ax=ax,
                            quasistatic_mean=quasistatic_mean)
            ax.set_title(LAW_LABELS.get(law, law), fontsize="small")
    _figure_legend(fig, axes[0, 0], extra=_key_handles(axes.ravel()))
    return fig


# --------------------------------------------------------------------------------------------
# Master curves
# --------------------------------------------------------------------------------------------


def plot_master(master: pd.DataFrame, fits_master: pd.DataFrame | None, quantity: str,
                law: str, scaling: str = "G", nearfield: str = "none",
                ax: Axes | None = None, experimental: bool | None = None) -> Axes:
    """Reduced quantity versus reduced rate for one law, one series per phi, master fit dashed.

    Error bars: ``y_err`` of :func:`analysis.flow_fits.master_data`, the standard error of the seed
    mean combined with the standard error of the sigma_y that normalises the curve.

    Parameters
    ----------
    master
        :func:`analysis.flow_fits.master_data` for this ``scaling``.
    fits_master
        :func:`analysis.flow_fits.fits_master`, or None.
    quantity
        ``"sigma"``, ``"N1"`` or ``"-N2"``.
    law, scaling, nearfield
        Which data.
    experimental
        Overlay the microgel curve 1 + 150 x^0.45 (default: for sigma with scaling "G").
    """
    ax = _axes(ax)
    data_all = master[(master["law"] == law) & (master["nearfield"] == nearfield)
                      & (master["quantity"] == quantity)] if len(master) else master
    styles = phi_styles(master["phi"]) if len(master) else {}
    for phi in sorted(data_all["phi"].unique()) if len(data_all) else []:
        data = data_all[np.isclose(data_all["phi"].to_numpy(dtype=float), phi)]
        ordered = data["ordered"].astype(bool).to_numpy()
        style = styles[float(phi)]
        _errorbar(ax, data["x"][~ordered], data["y"][~ordered], data["y_err"][~ordered],
                  label=rf"$\phi={phi:.2f}$", **dict(style))
        if ordered.any():
            _errorbar(ax, data["x"][ordered], data["y"][ordered], data["y_err"][ordered],
                      hollow=True, **dict(style))
    fit = _row(fits_master, law=law, nearfield=nearfield, scaling=scaling, quantity=quantity)
    x = _span(data_all["x"][_fitted(data_all, fit)]) if len(data_all) else np.array([])
    if fit is not None and x.size:
        _fit_line(ax, x, _hb_curve(fit, x), color="k", label="fit", zorder=3)
    if experimental is None:
        experimental = quantity == "sigma" and scaling == "G"
    if experimental and x.size:
        offset, k, m = EXPERIMENTAL_MICROGEL
        ax.plot(x, experimental_master_curve(x), color="0.6", linewidth=2.0, gid="experiment",
                zorder=1.5,
                label=rf"microgels: ${offset:g}+{k:g}x^{{{m:g}}}$")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(RATE_LABELS[scaling])
    ax.set_ylabel(REDUCED_LABELS[quantity])
    _no_data(ax)
    return ax


def fig6_master_curves(flow_mean: pd.DataFrame, fits_hb: pd.DataFrame,
                       fits_master: pd.DataFrame, statics: pd.DataFrame,
                       quasistatic_mean: pd.DataFrame | None = None) -> Figure:
    """Paper Fig. 6: master curves versus eta_s gdot/G, one row per law (n = 1.5, 3, 5, then
    the piecewise law), columns sigma/sigma_y, N1/sigma_y, -N2/sigma_y, with the master fits
    and, on the sigma panels, the experimental microgel line 1 + 150 x^0.45.

    sigma_y is the quasi-static yield stress of (law, phi) from ``quasistatic_mean`` where it
    is known, else the resolved free-fit one (:func:`analysis.flow_fits.master_data`); each row's
    title says which. Error bars: the standard error of the seed mean combined with that of
    sigma_y (:func:`plot_master`).
    """
    return _master_figure(flow_mean, fits_hb, fits_master, statics, "G", None,
                          quasistatic_mean)


def fig7_alt_scaling(flow_mean: pd.DataFrame, fits_hb: pd.DataFrame,
                     fits_master: pd.DataFrame, statics: pd.DataFrame,
                     law: str = "power1.5",
                     quasistatic_mean: pd.DataFrame | None = None) -> Figure:
    """Paper Fig. 7: the collapse versus eta_s gdot/(gamma_y^2 E*), gamma_y = sigma_y / G, for
    one law (n = 1.5), sigma_y and error bars as in :func:`fig6_master_curves`."""
    return _master_figure(flow_mean, fits_hb, fits_master, statics, "gamma_y", [law],
                          quasistatic_mean)


_SOURCE_TITLES = {"quasistatic": r"$\sigma_y$ quasi-static", "free": r"$\sigma_y$ from HB fit",
                  "mixed": r"$\sigma_y$ quasi-static / HB fit"}


def _master_figure(flow_mean: pd.DataFrame, fits_hb: pd.DataFrame, fits_master: pd.DataFrame,
                   statics: pd.DataFrame, scaling: str, laws: list[str] | None,
                   quasistatic_mean: pd.DataFrame | None = None) -> Figure:
    master = flow_fits.master_data(flow_mean, fits_hb, statics, scaling, quasistatic_mean) if (
        len(flow_mean) and len(statics) and (len(fits_hb) or quasistatic_mean is not None)
    ) else pd.DataFrame()
    if laws is None:
        laws = _law_order(flow_mean["law"]) if len(flow_mean) else []
    fig, axes = _grid(max(len(laws), 1), 3)
    for i, law in enumerate(laws or [None]):
        for j, quantity in enumerate(tbl.FLOW_QUANTITIES):
            ax = axes[i, j]
            if law is None or master.empty:
                ax.set_xlabel(RATE_LABELS[scaling])
                ax.set_ylabel(REDUCED_LABELS[quantity])
                _no_data(ax)
                continue
            plot_master(master, fits_master, quantity, law, scaling, ax=ax)
            title = LAW_LABELS.get(law, law)
            rows = master[(master["law"] == law) & (master["nearfield"] == "none")]
            if len(rows):
                source = flow_fits.combined_source(rows["yield_source"].to_numpy())
                title = f"{title}, {_SOURCE_TITLES.get(source, source)}"
            ax.set_title(title, fontsize="small")
    _figure_legend(fig, axes[0, 0])
    return fig


# --------------------------------------------------------------------------------------------
# Yield stress
# --------------------------------------------------------------------------------------------


def _log_ticks(axis: Any) -> None:
    """Readable ticks on a log axis spanning little more than a decade: 1-2-5 labels in plain
    numbers (0.05, 0.1, 0.2), no minor labels."""
    axis.set_major_locator(ticker.LogLocator(base=10.0, subs=(1.0, 2.0, 5.0), numticks=8))
    axis.set_major_formatter(ticker.FuncFormatter(lambda v, _pos: f"{v:g}"))
    axis.set_minor_formatter(ticker.NullFormatter())


def plot_yield_stress(fits_hb: pd.DataFrame, fits_statics: pd.DataFrame,
                      ax: Axes | None = None, nearfield: str = "none",
                      quasistatic_mean: pd.DataFrame | None = None) -> Axes:
    """sigma_y versus phi - phi_c per law, error bars 95% intervals.

    The quasi-static sigma_y is the seed mean of the quasi-static runs' steady means of sigma_xy
    (``quasistatic_mean``), the value held in the ``yield_source="quasistatic"`` HB fits; its
    interval is +- t_{0.975, sigma_y_dof} times its error (:func:`analysis.tables.held_interval`).
    A free HB yield's interval is the fit's 95% confidence interval (Student's t).

    With ``quasistatic_mean``: the quasi-static sigma_y (filled, interval
    :func:`analysis.tables.held_interval`) and, beside it (hollow, phi - phi_c x 1.04), the
    free Herschel-Bulkley yield of sigma of the ``nearfield`` curves with its 95% interval;
    a free yield whose interval reaches zero is drawn as an upper bound (hollow downward
    triangle at the top of the interval). Without: the free-fit values alone (filled). phi_c
    of each law from :func:`analysis.statics_fits.critical_phi` (the fixed-exponent G fit, else the
    free one, else the mean overlap's; none pinned at a bound); laws without phi_c are left
    out.
    """
    ax = _axes(ax)
    rows = fits_hb[(fits_hb["quantity"] == "sigma") & (fits_hb["nearfield"] == nearfield)] if (
        len(fits_hb)) else fits_hb
    if len(rows) and "yield_source" in rows.columns:
        rows = rows[rows["yield_source"] == "free"]
    if len(rows) and "reason" in rows.columns:
        rows = rows[[tbl.fit_usable(r) for r in rows["reason"]]]
    qs = quasistatic_mean if quasistatic_mean is not None and len(quasistatic_mean) else None
    laws = _law_order((list(rows["law"]) if len(rows) else [])
                      + (list(qs["law"]) if qs is not None else []))
    styles = _law_styles(laws)
    drawn_qs = drawn_free = drawn_bound = False
    for law in laws:
        phi_c = statics_fits.critical_phi(fits_statics, law) if len(fits_statics) else float("nan")
        if not np.isfinite(phi_c):
            continue
        label = LAW_LABELS.get(law, law)
        if qs is not None:
            data = qs[qs["law"] == law].sort_values("phi")
            y = data["sigma_y"].to_numpy(dtype=float)
            dof = data["sigma_y_dof"] if "sigma_y_dof" in data.columns else np.inf
            lo, hi = tbl.held_interval(y, data["sigma_y_err"], dof)
            drawn = _errorbar(ax, data["phi"].to_numpy(dtype=float) - phi_c, y, hi - y,
                              label=label, **styles[law])
            drawn_qs |= drawn is not None
            label = None if drawn is not None else label
        data = rows[rows["law"] == law].sort_values("phi") if len(rows) else rows
        if len(data):
            x = (data["phi"].to_numpy(dtype=float) - phi_c) * (1.04 if qs is not None else 1.0)
            y = data["yield"].to_numpy(dtype=float)
            hi = data["yield_hi"].to_numpy(dtype=float)
            # a free yield whose interval reaches zero is only an upper bound: drawn as one
            # (a downward triangle at the top of its interval), not as a value on a log axis
            resolved = data["yield_lo"].to_numpy(dtype=float) > 0
            err = np.nan_to_num(np.abs(hi - y))
            drawn = _errorbar(ax, x[resolved], y[resolved], err[resolved], label=label,
                              hollow=qs is not None, **styles[law])
            drawn_free |= drawn is not None
            label = None if drawn is not None else label
            style = {**styles[law], "marker": "v"}
            bound = _errorbar(ax, x[~resolved], hi[~resolved], None, label=label,
                              hollow=True, **style)
            drawn_bound |= bound is not None
    ax.set_xscale("log")
    ax.set_yscale("log")
    _log_ticks(ax.xaxis)
    ax.set_xlabel(r"$\phi-\phi_c$")
    ax.set_ylabel(r"$\sigma_y/E^*$")
    extra = []
    if drawn_qs:
        extra.append(Line2D([], [], color="k", marker="o", linestyle="none", markersize=4,
                            label="quasi-static"))
    if drawn_qs and drawn_free:
        extra.append(Line2D([], [], color="k", marker="o", linestyle="none", markersize=4,
                            markerfacecolor="none", label="HB fit, yield free"))
    if drawn_bound:
        extra.append(Line2D([], [], color="k", marker="v", linestyle="none", markersize=4,
                            markerfacecolor="none",
                            label="HB fit, yield free: upper bound\n(its interval reaches 0)"))
    handles, labels = ax.get_legend_handles_labels()
    if handles:  # beside the panel: the points fill it from corner to corner
        ax.legend(handles + extra, labels + [h.get_label() for h in extra],
                  fontsize="x-small", frameon=False, loc="upper left",
                  bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    _no_data(ax)
    return ax


def figS2_yield_stress(fits_hb: pd.DataFrame, fits_statics: pd.DataFrame,
                       quasistatic_mean: pd.DataFrame | None = None) -> Figure:
    """Supplementary figure: sigma_y versus phi - phi_c for each law (one panel): the
    quasi-static values with the free-fit ones beside them, error bars 95% intervals
    (:func:`plot_yield_stress`)."""
    fig = Figure(figsize=(PANEL_SIZE[0] * 1.8, PANEL_SIZE[1]), layout="constrained")
    plot_yield_stress(fits_hb, fits_statics, ax=fig.add_subplot(),
                      quasistatic_mean=quasistatic_mean)
    return fig


# --------------------------------------------------------------------------------------------
# Dispatch for the workflow
# --------------------------------------------------------------------------------------------

#: Figure name (:data:`analysis.figure_names.FIGURE_NAMES`) -> (function, names of the
#: tables it takes, in order).
FIGURES: Mapping[str, tuple[Any, tuple[str, ...]]] = {
    "fig2_modulus": (fig2_modulus, ("statics", "fits_statics")),
    "fig3_contacts": (fig3_contacts, ("statics", "fits_statics")),
    "fig4_nearfield": (fig4_nearfield, ("flow_mean", "fits_hb")),
    "fig5_flow_curves": (fig5_flow_curves, ("flow_mean", "fits_hb")),
    "fig6_master_curves": (fig6_master_curves, ("flow_mean", "fits_hb", "fits_master",
                                                "statics")),
    "fig7_alt_scaling": (fig7_alt_scaling, ("flow_mean", "fits_hb", "fits_master", "statics")),
    "figS2_yield_stress": (figS2_yield_stress, ("fits_hb", "fits_statics")),
}


if tuple(FIGURES) != FIGURE_NAMES:  # the workflow makes one job per name of FIGURE_NAMES
    raise ImportError(f"analysis.plots.FIGURES {list(FIGURES)} must list FIGURE_NAMES "
                      f"{list(FIGURE_NAMES)} (analysis/figure_names.py), in that order")


#: Figure name -> tables it uses when given (passed by keyword), absent otherwise.
OPTIONAL_TABLES: Mapping[str, tuple[str, ...]] = {
    "fig4_nearfield": ("quasistatic_mean",),
    "fig5_flow_curves": ("quasistatic_mean",),
    "fig6_master_curves": ("quasistatic_mean",),
    "fig7_alt_scaling": ("quasistatic_mean",),
    "figS2_yield_stress": ("quasistatic_mean",),
}


def make_figure(name: str, tables: Mapping[str, pd.DataFrame]) -> Figure:
    """Build the figure ``name`` (a key of :data:`FIGURES`) from the named tables.

    Parameters
    ----------
    name
        e.g. ``"fig5_flow_curves"``.
    tables
        Table name -> DataFrame: statics, flow_mean, fits_statics, fits_hb, fits_master, and
        optionally quasistatic_mean (:data:`OPTIONAL_TABLES`; figures are made without it
        too); extra entries are ignored.

    Raises
    ------
    KeyError
        Unknown figure name, or a table it needs is missing.
    """
    if name not in FIGURES:
        raise KeyError(f"unknown figure {name!r}; known: {sorted(FIGURES)}")
    function, needed = FIGURES[name]
    missing = [t for t in needed if t not in tables]
    if missing:
        raise KeyError(f"figure {name!r} needs tables {missing}")
    optional = {t: tables[t] for t in OPTIONAL_TABLES.get(name, ()) if t in tables}
    fig = function(*(tables[t] for t in needed), **optional)
    for ax in fig.axes:
        for axis, scale in ((ax.xaxis, ax.get_xscale()), (ax.yaxis, ax.get_yscale())):
            if scale == "log":
                _readable_log(axis)
    return fig


def _readable_log(axis: Any) -> None:
    """Tick labels that never crowd: on a log axis spanning less than two decades, 1-2-5
    labels in plain numbers (:func:`_log_ticks`), on a wider one the decades alone (the
    minor labels that matplotlib adds to short axes, "6 x 10^0", would overlap)."""
    lo, hi = sorted(axis.get_view_interval())
    if lo > 0 and np.log10(hi / lo) < 2.0:
        _log_ticks(axis)
    else:
        axis.set_minor_formatter(ticker.NullFormatter())
