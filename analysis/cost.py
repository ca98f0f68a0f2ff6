"""What a campaign costs: core-hours of its shear and quasi-static runs, from measured runs.

Everything here extrapolates a *measured* campaign (the default one, N = 200) to a *target*
config (the paper's, N = 10,000). Costs are core-seconds on one core per job.

Shear runs
----------
A shear run of N particles at rate gdot with time step dt to strain S takes S / (gdot dt)
steps; its cost is N times that times the measured wall time per particle-step c (LAMMPS's
loop time, so without start-up). The time step of the overdamped scheme is set by the
stiffness of the contacts (an intensive property of a (law, phi)), so dt measured on a small
packing carries over to the paper-scale one, and at high rates by the largest strain per
step: dt = min(dt_stiff, strain_step_max / gdot). A run sets its stiffness step once, from
its start configuration (with chained rates the end state of the next higher rate), and the
sheared structure is less compressed the lower the rate, so dt_stiff grows as the rate falls
(14x from eta_s gdot/G = 1e-2 to 1e-4 for n = 5 at phi = 0.70 in the default campaign): each
target rate takes the dt_stiff measured at its nearest measured rate (below the measured
rates, the lowest one's: dt errs low and the cost high), and the (law, phi) median of the
uncapped runs where the strain cap set every measured dt of that rate. c is taken per
measured (law, near-field, phi, rate), because it grows with the strain per step (more
neighbour-list rebuilds) and with the near-field drag; at N = 200 it is 2-3x what it is at
N = 10,000 (bench/bench_plugin.out), so the estimate errs high.

Where a run stops (:func:`stop_strain`). The stop rule (:mod:`analysis.steady`) ends a run
once the standard error of its steady mean, sem = sqrt(var tau / S_ss) (tau the correlation
strain g dgamma_sample, S_ss the steady window), is at most p |mean|, and the window is at
least ``strain_steady_min``; otherwise at ``strain_max``. So the steady strain needed is

    S_ss = tau r^2 / p^2,    r = std / |mean| of sigma_xy in the steady window,

and since sigma_xy is an intensive average over N particles, r^2 ∝ 1/N: a run measured at
N_m with (tau, r) needs, at N and precision p,

    S = max(S_transient, strain_transient_min) + max(tau' r^2 (N_m / N) / p^2, strain_steady_min),
    tau' = max(tau, sample spacing of the target)  (g >= 1: tau is at least one sample),

rounded up to the next stop-rule check (``strain_restart``) and clipped to ``strain_max``;
the target's ``strain_transient_min`` bounds the measured transient from below, as the stop
rule's window never starts before it.
Assumed: the transient strain and the correlation strain do not depend on N (the transient is
a strain of the flow, tau the strain between plastic rearrangements that decorrelate the
stress), and the drift check never holds a run back. tau, r^2 and the transient are the
means over the measured seeds of a (law, near-field, phi, rate); a target point not measured
takes the same near-field model (else the plain runs), the nearest measured phi of the law
and the nearest measured rate in log(eta_s gdot / G) (the paper's lowest rate, 1e-5, takes
the default's lowest, 1e-4: its cost per strain unit is exact, its r and tau are those of a
faster flow). The upper bound runs every shear run to ``strain_max``.

Quasi-static runs
-----------------
A quasi-static run is S / dgamma affine steps, each relaxed by FIRE (or CG) until the net
force is below tolerance; one relaxation iteration costs about one force evaluation, so the
cost is

    N x c_it x (iterations per step) x S / dgamma,

with c_it the core-seconds per particle per iteration of the measured runs (the job's wall
seconds from its Snakemake benchmark file over N x the run's total iterations, so start-up is
charged to the iterations: an overestimate at N = 200), and the iterations per step measured
per (law, phi). Iterations per step are kept at the measured value when dgamma changes (steps
∝ 1/dgamma; a smaller step starts closer to the next minimum, so this errs high), and grow
with N like N^(1/3): the iterations of a first-order minimiser grow like the square root of
the condition number of the Hessian, lambda_max / lambda_min, and the softest non-trivial
modes of a jammed packing are transverse plane waves of wavelength L, lambda_min ∝ L^-2 ∝
N^(-2/3) at fixed stiffness (:data:`analysis.runtime.QS_ITERATIONS_N_EXPONENT`). The strain S
is the stop-rule estimate above with the target's quasi-static precision, strain_steady_min,
strain_max and check interval, the sample spacing being dgamma.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterable, Mapping
from itertools import product
from typing import Any

import numpy as np
import pandas as pd

from analysis import grid
from analysis.runtime import ADAPT_STEPS_B, QS_ITERATIONS_N_EXPONENT
from analysis.stoprule import StopRule

#: Keys of a measured shear point.
SHEAR_KEYS = ("law", "nearfield", "phi", "rate_G")


# --------------------------------------------------------------------------------------------
# The stop rule
# --------------------------------------------------------------------------------------------


def relative_std(strain: np.ndarray, sigma: np.ndarray, strain_transient: float) -> float:
    """std / |mean| (ddof=1) of ``sigma`` over the steady window ``strain >= strain_transient``.

    NaN when the window has fewer than 2 samples, the transient is not finite or the mean is 0.
    """
    strain = np.asarray(strain, dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    if not np.isfinite(strain_transient):
        return float("nan")
    window = sigma[strain >= strain_transient]
    if window.size < 2 or window.mean() == 0.0:
        return float("nan")
    return float(window.std(ddof=1) / abs(window.mean()))


def stop_strain(
    transient: float,
    correlation_strain: float,
    rel_std: float,
    n_measured: float,
    n_target: float,
    rule: StopRule,
    check: float | None = None,
    spacing: float = 0.0,
) -> float:
    """Estimated strain at which the stop rule ends a run (module docstring).

    Parameters
    ----------
    transient
        Strain of the end of the start-up transient (measured).
    correlation_strain
        Correlation strain tau of sigma_xy in the steady window (measured).
    rel_std
        std / |mean| of sigma_xy in the steady window, measured with ``n_measured`` particles.
    n_measured, n_target
        Particles of the measured and of the target run.
    rule
        The target's stop rule: its precision (the relative standard error of the steady
        mean), shortest steady window, largest strain, and strain_transient_min (the window
        starts there at the earliest).
    check
        Strain between two stop-rule checks (the rule stops only there); None: anywhere.
    spacing
        The target's sample spacing in strain, the smallest possible correlation strain.

    Returns
    -------
    float
        max(transient, strain_transient_min)
        + max(tau' r^2 n_measured / n_target / precision^2, strain_steady_min),
        rounded up to a multiple of ``check``, at most ``strain_max``; ``strain_max`` if any
        measured input is not finite.
    """
    values = (transient, correlation_strain, rel_std)
    if not all(np.isfinite(v) for v in values):
        return float(rule.strain_max)
    tau = max(float(correlation_strain), float(spacing))
    needed = tau * rel_std**2 * (n_measured / n_target) / rule.precision**2
    strain = (max(float(transient), rule.strain_transient_min, 0.0)
              + max(needed, rule.strain_steady_min))
    if check:
        strain = math.ceil(strain / check - 1e-9) * check
    return float(min(strain, rule.strain_max))


# --------------------------------------------------------------------------------------------
# Measured shear runs
# --------------------------------------------------------------------------------------------


def _capped(frame: pd.DataFrame) -> pd.Series:
    return pd.Series(
        np.isclose(frame["dt"] * frame["rate_Estar"], frame["strain_step_max"], rtol=1e-6),
        index=frame.index,
    )


def cost_table(runs: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """Seconds per particle-step and the stiffness time step per (law, phi).

    Parameters
    ----------
    runs
        One mapping per measured shear run with ``law``, ``phi``, ``rate_Estar``,
        ``dt`` (eta_s/E*), ``loop_seconds``, ``steps``, ``atoms``, ``procs`` and
        ``strain_step_max``.

    Returns
    -------
    pandas.DataFrame
        law, phi, dt_stiff (the median time step of the runs that the strain cap did
        not set), core_s_per_particle_step (median over all runs, core-seconds).
    """
    frame = pd.DataFrame(list(runs))
    frame["core_s_per_particle_step"] = (
        frame["loop_seconds"] * frame["procs"] / (frame["steps"] * frame["atoms"])
    )
    capped = _capped(frame)
    # the adaptive step's dt is its first one, not a stiffness step
    fixed = frame.get("integrator", pd.Series("euler", index=frame.index)) != "adaptive"
    rows = []
    for (law, phi), group in frame.groupby(["law", "phi"]):
        free = group[~capped[group.index] & fixed[group.index]]
        rows.append(
            {
                "law": law,
                "phi": phi,
                "dt_stiff": float(free["dt"].median()) if len(free) else np.nan,
                "core_s_per_particle_step": float(group["core_s_per_particle_step"].median()),
            }
        )
    return pd.DataFrame(rows)


def shear_table(runs: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """Cost and stop-rule statistics per measured (law, nearfield, phi, rate_G), over seeds.

    Parameters
    ----------
    runs
        One mapping per measured shear run: the keys of :func:`cost_table` and ``nearfield``,
        ``rate_G`` (eta_s gdot / G), ``n_particles``, ``strain_transient``,
        ``correlation_strain``, ``rel_std`` (:func:`relative_std`), ``strain_total`` (strain
        reached) and ``stop_reason``.

    Returns
    -------
    pandas.DataFrame
        law, nearfield, phi, rate_G, rate_Estar, n_seeds, n_particles, dt (median over
        seeds), dt_capped (every seed's dt set by strain_step_max), dt_stiff (of the (law,
        phi), from :func:`cost_table`; the largest dt of the (law, phi) where every run was
        capped by the strain per step), core_s_per_particle_step (median over seeds),
        strain_transient, correlation_strain, rel_std2 (mean of r^2), rel_std (its square
        root), strain_total (mean), n_strain_max (runs stopped by strain_max), integrator
        (that of the first seed's run), steps_per_strain (the adaptive step's, mean over
        seeds; NaN for a fixed step).
    """
    runs = list(runs)
    frame = pd.DataFrame(runs)
    if "integrator" not in frame:
        frame["integrator"] = "euler"
    if "steps_per_strain" not in frame:
        frame["steps_per_strain"] = np.nan
    frame["core_s_per_particle_step"] = (
        frame["loop_seconds"] * frame["procs"] / (frame["steps"] * frame["atoms"])
    )
    stiff = cost_table(runs).set_index(["law", "phi"])["dt_stiff"]
    # every run of a (law, phi) capped by the strain per step: dt_stiff is at least their
    # largest dt, which then stands for it (the cost errs high)
    largest = frame.groupby(["law", "phi"])["dt"].max()
    stiff = stiff.fillna(largest)
    capped = _capped(frame)
    rows = []
    for key, group in frame.groupby(list(SHEAR_KEYS), sort=True):
        rel2 = float(np.mean(group["rel_std"].to_numpy(dtype=float) ** 2))
        rows.append(
            dict(zip(SHEAR_KEYS, key, strict=True))
            | {
                "rate_Estar": float(group["rate_Estar"].mean()),
                "n_seeds": len(group),
                "n_particles": int(group["n_particles"].iloc[0]),
                "dt": float(group["dt"].median()),
                "dt_capped": bool(capped[group.index].all()),
                "dt_stiff": float(stiff.loc[(key[0], key[2])]),
                "core_s_per_particle_step": float(group["core_s_per_particle_step"].median()),
                "strain_transient": float(group["strain_transient"].mean()),
                "correlation_strain": float(group["correlation_strain"].mean()),
                "rel_std2": rel2,
                "rel_std": math.sqrt(rel2),
                "strain_total": float(group["strain_total"].mean()),
                "n_strain_max": int((group["stop_reason"] == "strain_max").sum()),
                "integrator": str(group["integrator"].iloc[0]),
                "steps_per_strain": float(group["steps_per_strain"].mean()),
            }
        )
    return pd.DataFrame(rows)


def _nearest_phi(frame: pd.DataFrame, phi: float) -> pd.DataFrame:
    phis = frame["phi"].to_numpy(dtype=float)
    best = phis[int(np.argmin(np.abs(phis - phi)))]
    return frame[np.isclose(phis, best)]


def nearest_measured(table: pd.DataFrame, law: str, nearfield: str, phi: float,
                     rate_G: float | None = None) -> pd.Series:
    """The measured row standing for a target point (module docstring).

    Same law; the same near-field model if measured, else ``"none"``; the nearest measured
    phi; with ``rate_G``, the nearest measured rate in log(rate_G).

    Raises
    ------
    KeyError
        The law was not measured (or, for a near-field model, neither it nor "none").
    """
    rows = table[table["law"] == law]
    if "nearfield" in rows.columns:
        same = rows[rows["nearfield"] == nearfield]
        rows = same if len(same) else rows[rows["nearfield"] == "none"]
    if rows.empty:
        raise KeyError(f"law={law} nearfield={nearfield}: not measured")
    rows = _nearest_phi(rows, phi)
    if rate_G is not None:
        logs = np.log10(rows["rate_G"].to_numpy(dtype=float))
        rows = rows.iloc[[int(np.argmin(np.abs(logs - math.log10(rate_G))))]]
    return rows.iloc[0]


# --------------------------------------------------------------------------------------------
# Measured quasi-static runs
# --------------------------------------------------------------------------------------------


def quasistatic_table(runs: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """Cost and stop-rule statistics per measured quasi-static (law, phi), over seeds.

    Parameters
    ----------
    runs
        One mapping per measured quasi-static run: ``law``, ``phi``, ``n_particles``,
        ``seconds`` (wall seconds of the job on one core, the benchmark file's ``s``),
        ``iterations`` (relaxation iterations of the whole run), ``steps`` (strain steps),
        ``dgamma``, ``strain_transient``, ``correlation_strain``, ``rel_std``,
        ``strain_total`` and ``stop_reason``.

    Returns
    -------
    pandas.DataFrame
        law, phi, n_seeds, n_particles, dgamma, core_s_per_particle_iteration (median over
        seeds of seconds / (N iterations)), iterations_per_step (total iterations over total
        steps of the seeds), iterations_per_strain, strain_transient, correlation_strain,
        rel_std2 (mean of r^2), rel_std, strain_total (mean), seconds (sum over seeds),
        n_strain_max.
    """
    frame = pd.DataFrame(list(runs))
    frame["c_it"] = frame["seconds"] / (frame["n_particles"] * frame["iterations"])
    rows = []
    for (law, phi), group in frame.groupby(["law", "phi"], sort=True):
        per_step = float(group["iterations"].sum() / group["steps"].sum())
        dgamma = float(group["dgamma"].iloc[0])
        rel2 = float(np.mean(group["rel_std"].to_numpy(dtype=float) ** 2))
        rows.append({
            "law": law, "phi": phi, "n_seeds": len(group),
            "n_particles": int(group["n_particles"].iloc[0]), "dgamma": dgamma,
            "core_s_per_particle_iteration": float(group["c_it"].median()),
            "iterations_per_step": per_step, "iterations_per_strain": per_step / dgamma,
            "strain_transient": float(group["strain_transient"].mean()),
            "correlation_strain": float(group["correlation_strain"].mean()),
            "rel_std2": rel2, "rel_std": math.sqrt(rel2),
            "strain_total": float(group["strain_total"].mean()),
            "seconds": float(group["seconds"].sum()),
            "n_strain_max": int((group["stop_reason"] == "strain_max").sum()),
        })
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------------
# The target campaign
# --------------------------------------------------------------------------------------------


def flow_points(config: Mapping[str, Any]) -> list[tuple[str, str, float]]:
    """(law, nearfield, phi) of every flow curve of a config (:func:`analysis.grid.flow_curves`,
    phi as a number)."""
    return [(law, nearfield, float(phi)) for law, nearfield, phi in grid.flow_curves(config)]


def stiffness_step(row: Mapping[str, Any]) -> float:
    """The stiffness time step of a :func:`shear_table` row: its own dt unless the strain cap
    set it, else the (law, phi) median ``dt_stiff`` (module docstring)."""
    return float(row["dt_stiff"] if row["dt_capped"] else row["dt"])


def _modulus(moduli: Mapping[tuple[str, float], float], law: str, phi: float) -> float:
    phis = np.array([p for (lw, p) in moduli if lw == law], dtype=float)
    if phis.size == 0:
        raise KeyError(f"no modulus of law={law}")
    return float(moduli[(law, float(phis[int(np.argmin(np.abs(phis - phi)))]))])


def campaign_core_hours(
    measured: pd.DataFrame,
    config: Mapping[str, Any],
    moduli: Mapping[tuple[str, float], float],
    upper: bool = False,
    adaptive_size_factor: float = 1.0,
) -> pd.DataFrame:
    """Core-hours of every shear run (law, nearfield, phi, rate) of a config, all seeds.

    Parameters
    ----------
    measured
        :func:`shear_table` of the measured campaign.
    config
        The target config (n_particles, seeds, laws, phi, its shear and nearfield sections).
    moduli
        G per (law, phi) (the nearest phi is used), to convert rates in units of G.
    upper
        Every run to ``shear.strain_max`` instead of the stop-rule estimate.
    adaptive_size_factor
        Steps per strain unit of the adaptive step at the target's N over those at the
        measured N (more particles, more plastic events at a time: measured at N = 9600 in
        bench/bench_lowrate.out). A point whose nearest measured run took the adaptive step
        takes its steps per strain unit, scaled by this and by (rate_G / measured
        rate_G)^-ADAPT_STEPS_B (analysis.runtime).

    Returns
    -------
    pandas.DataFrame
        law, nearfield, phi, rate (config units), rate_G, rate_Estar, strain (per run),
        steps (per run), core_hours (over the seeds).
    """
    shear = config["shear"]
    n = config["n_particles"]
    seeds = len(config["seeds"])
    rows = []
    for law, nearfield, phi in flow_points(config):
        G = _modulus(moduli, law, phi)
        for rate in map(float, grid.curve_rates(config, law, nearfield)):
            rate_estar = grid.rate_estar(rate, G, shear["rate_units"])
            rate_G = grid.rate_g(rate, G, shear["rate_units"])
            m = nearest_measured(measured, law, nearfield, phi, rate_G)
            dt = min(stiffness_step(m), shear["strain_step_max"] / rate_estar)
            if upper:
                strain = float(shear["strain_max"])
            else:
                strain = stop_strain(
                    m["strain_transient"], m["correlation_strain"], m["rel_std"],
                    m["n_particles"], n, StopRule.from_config(shear, "shear"),
                    check=shear.get("strain_restart"), spacing=shear.get("strain_sample", 0.0),
                )
            steps = strain / (rate_estar * dt)
            if m["integrator"] == "adaptive":
                steps = strain * _adaptive_per_strain(m, rate_G, adaptive_size_factor)
            seconds = steps * n * float(m["core_s_per_particle_step"]) * seeds
            # a target that may take the adaptive step takes it where it is cheaper than the
            # measured run's fixed step extrapolated (which grows as 1 / rate)
            adaptive = _nearest_adaptive(measured, law, nearfield, phi, rate_G)
            if (shear.get("integrator") == "adaptive" and nearfield == "none"
                    and adaptive is not None and m["integrator"] != "adaptive"):
                a_steps = strain * _adaptive_per_strain(adaptive, rate_G, adaptive_size_factor)
                a_seconds = a_steps * n * float(adaptive["core_s_per_particle_step"]) * seeds
                if a_seconds < seconds:
                    steps, seconds = a_steps, a_seconds
            rows.append({
                "law": law, "nearfield": nearfield, "phi": phi, "rate": rate,
                "rate_G": rate_G, "rate_Estar": rate_estar, "strain": strain, "steps": steps,
                "core_hours": seconds / 3600.0,
            })
    return pd.DataFrame(rows)


def _adaptive_per_strain(row: Mapping[str, Any], rate_G: float, size_factor: float) -> float:
    """Steps per strain unit of the adaptive step at ``rate_G``, from a measured adaptive row."""
    return float(row["steps_per_strain"]) * size_factor * (
        rate_G / float(row["rate_G"])) ** -ADAPT_STEPS_B


def _nearest_adaptive(measured: pd.DataFrame, law: str, nearfield: str, phi: float,
                      rate_G: float) -> pd.Series | None:
    """The measured adaptive run of (law, nearfield, nearest phi) nearest to ``rate_G``."""
    rows = measured[(measured["law"] == law) & (measured["nearfield"] == nearfield)
                    & (measured["integrator"] == "adaptive")]
    if not len(rows):
        return None
    rows = _nearest_phi(rows, phi)
    logs = np.log10(rows["rate_G"].to_numpy(dtype=float))
    return rows.iloc[int(np.argmin(np.abs(logs - math.log10(rate_G))))]


def quasistatic_core_hours(
    measured: pd.DataFrame,
    config: Mapping[str, Any],
    upper: bool = False,
    exponent: float = QS_ITERATIONS_N_EXPONENT,
) -> pd.DataFrame:
    """Core-hours of every quasi-static run (law, phi) of a config, all seeds.

    Parameters
    ----------
    measured
        :func:`quasistatic_table` of the measured campaign.
    config
        The target config (n_particles, seeds, laws, phi, its quasistatic section).
    upper
        Every run to ``quasistatic.strain_max`` instead of the stop-rule estimate.
    exponent
        Iterations per step grow like N^exponent.

    Returns
    -------
    pandas.DataFrame
        law, phi, strain, steps, iterations_per_step (at the target's N), core_hours.
    """
    qs = config["quasistatic"]
    n = config["n_particles"]
    seeds = len(config["seeds"])
    rows = []
    for law, phi in product(config["laws"], config["phi"]):
        m = nearest_measured(measured, law, "none", float(phi))
        if upper:
            strain = float(qs["strain_max"])
        else:
            strain = stop_strain(
                m["strain_transient"], m["correlation_strain"], m["rel_std"],
                m["n_particles"], n, StopRule.from_config(qs, "quasistatic"),
                check=qs.get("strain_restart"), spacing=qs["dgamma"],
            )
        steps = strain / qs["dgamma"]
        per_step = float(m["iterations_per_step"]) * (n / float(m["n_particles"])) ** exponent
        seconds = n * float(m["core_s_per_particle_iteration"]) * per_step * steps * seeds
        rows.append({
            "law": law, "phi": float(phi), "strain": strain, "steps": steps,
            "iterations_per_step": per_step, "core_hours": seconds / 3600.0,
        })
    return pd.DataFrame(rows)


def where_the_hours_go(shear: pd.DataFrame, quasistatic: pd.DataFrame) -> pd.DataFrame:
    """Core-hours per stage: the quasi-static runs, then each shear rate (highest first).

    Returns
    -------
    pandas.DataFrame
        stage ("quasi-static" or "rate_G <x>"), core_hours, share (of the total).
    """
    rows = [{"stage": "quasi-static", "core_hours": float(quasistatic["core_hours"].sum())}]
    for rate, group in shear.groupby("rate_G", sort=True):
        rows.append({"stage": f"rate_G {rate:.0e}", "core_hours": float(group["core_hours"].sum()),
                     "_order": -rate})
    out = pd.DataFrame(rows)
    out["_order"] = out["_order"].fillna(-np.inf)
    out = out.sort_values("_order").drop(columns="_order").reset_index(drop=True)
    out["share"] = out["core_hours"] / out["core_hours"].sum()
    return out


def per_law_and_stage(shear: pd.DataFrame, quasistatic: pd.DataFrame) -> pd.DataFrame:
    """Core-hours per law: quasi-static, plain shear, near-field shear, and their total."""
    plain = shear[shear["nearfield"] == "none"].groupby("law")["core_hours"].sum()
    near = shear[shear["nearfield"] != "none"].groupby("law")["core_hours"].sum()
    qs = quasistatic.groupby("law")["core_hours"].sum()
    out = pd.DataFrame({"quasi-static": qs, "shear plain": plain, "shear near-field": near})
    out = out.fillna(0.0)
    out["total"] = out.sum(axis=1)
    out.index.name = "law"
    return out


# --------------------------------------------------------------------------------------------
# The yield stress by the two routes
# --------------------------------------------------------------------------------------------


def dynamic_rate_for_error(k: float, m: float, G: float, err: float) -> float:
    """x* = eta_s gdot / G at which the HB excess stress k (x G)^m equals ``err``.

    With sigma = sigma_y + k (eta_s gdot / E*)^m and eta_s gdot / E* = x G:
    x* = (err / k)^(1/m) / G. NaN unless k, m, G, err are positive and finite.
    """
    values = (k, m, G, err)
    if not all(np.isfinite(v) and v > 0 for v in values):
        return float("nan")
    return float((err / k) ** (1.0 / m) / G)


def dynamic_yield_core_seconds(
    x_star: float,
    G: float,
    err: float,
    sigma: float,
    n_particles: int,
    n_seeds: int,
    dt_stiff: float,
    core_s_per_particle_step: float,
    correlation_strain: float,
    rel_std: float,
    transient: float,
    strain_steady_min: float,
    strain_step_max: float = 1e-3,
) -> tuple[float, float]:
    """Core-seconds and strain per seed of shear runs at x* whose seed mean has error ``err``.

    ``n_seeds`` runs of ``n_particles`` (as measured, so r needs no N scaling), each with a
    relative error sqrt(n_seeds) err / sigma of its own mean, so each needs a steady strain
    tau r^2 sigma^2 / (n_seeds err^2) (at least ``strain_steady_min``) after its transient.
    The time step is min(dt_stiff, strain_step_max / (x* G)).

    Returns
    -------
    (core_seconds, strain_per_seed); NaN for a NaN x* or NaN run statistics.
    """
    if not np.isfinite(x_star):
        return float("nan"), float("nan")
    precision = math.sqrt(n_seeds) * err / sigma
    if not all(np.isfinite(v) for v in (transient, correlation_strain, rel_std)):
        return float("nan"), float("nan")
    no_cap = StopRule(precision, strain_steady_min, strain_max=sys.float_info.max)
    strain = stop_strain(transient, correlation_strain, rel_std, n_particles, n_particles, no_cap)
    rate_estar = x_star * G
    dt = min(dt_stiff, strain_step_max / rate_estar)
    steps = strain / (rate_estar * dt)
    return float(steps * n_particles * core_s_per_particle_step * n_seeds), strain
