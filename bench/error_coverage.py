"""Do the error bars cover? The steady-state errors on synthetic series and on a campaign.

Measures why the steady-shear errors of DRIVER_VERSION 2 were about 2x too small and checks
the estimator that replaces them (:func:`analysis.steady.mean_errors`, used by the stop rule
and the tables alike). Every synthetic series is an AR(1) process x_i = rho x_{i-1} + noise,
whose statistical inefficiency g = (1 + rho) / (1 - rho) (in samples) and mean are known,
sampled as the default campaign samples its shear runs (config/config.yaml, ``shear``: every
0.02 strain, at most 5 strain units). The estimators compared:

- ``pymbar``: the old stop rule's sqrt(g var / n), g = pymbar's statistical inefficiency
  (autocorrelation summed up to its first zero crossing);
- ``blocking``: the old tables' Flyvbjerg-Petersen blocking at the Lee-Needs-Towler block size
  (``flow.csv``'s ``_sem`` of DRIVER_VERSION 2);
- ``raw``: the new estimator without its small-sample factor (pymbar's autocovariance sum,
  corrected for the subtraction of the mean);
- ``new``: the new estimator, ``raw`` x t_{0.975, dof} / 1.96 (dof = n_eff / 2 for one
  series, 3 n_eff / 4 for three pooled).

Sections (the candidate causes of issue 18, item 4, each measured):

1. Bias and too few effective samples: fixed windows of n = 100, 200, 400 samples, g = 15, 30,
   60: the median error over the true one, the mean variance over the true one, and the
   coverage of mean +- 1.96 error; then three components pooled (as the stresses of a run),
   their noise correlated with coefficient r = 0, 0.5, 0.9.
2. Window chosen where g happens to be low, and 3. transient cut too early: series of 251
   samples (strain 0-5), g uniform in 15-60, 10% noise, stationary or with a start-up (an
   exponential relaxation from 30% above the steady value, decay strain 0.3, 0.6, 1; a stress
   overshoot, a bump 20% high at strain 1.2): bias and coverage (new estimator) with the
   window from strain 1 (the new rule), from the first crossing of the second half's mean,
   from the old rule's start (the later of Chodera's n/g maximum, the first crossing and
   strain 1), and from ``settle`` (a candidate not taken: the start moved on while the
   window's first quarter differs from the rest by more than 2 errors).
4. The default stop rule, run as analysis/jobs.py runs it (a verdict after every 0.5 strain,
   on the series so far) on stationary series with g uniform in 15-60 and a relative noise of
   10% (errors of 2-8% of the mean, as the campaign's): stop reasons, coverage of the
   stopped run's mean +- 1.96 sem, old rule (estimator and window) against new.
5. The campaign (``RESULTS``, default results/default): for every pair of seeds 1 and 2 at the
   same (law, near-field, phi, rate), no run ordered, z = (x1 - x2) / sqrt(e1^2 + e2^2) for
   sigma, N1 and N2, and the same over the quasi-static sigma_y, N1_y, N2_y pooled: rms z,
   the fraction beyond 1.96 and the largest |z|, with the errors of the tables
   (``tables/flow.csv``, ``tables/quasistatic.csv``) and with the new rule applied post hoc
   to the stored series (window and error, as analysis.campaign computes the tables; the
   series run only as far as the campaign's own stop rule let them); the combinations of
   old and new window and estimator separate the causes. Then n_eff, the cut M / g and the
   fraction of reliable errors.

Run from the repository root::

    .venv/bin/python bench/error_coverage.py [RESULTS] > bench/error_coverage.out

(about two minutes on one core). ``--series`` sets the synthetic series per case.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.signal import lfilter

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analysis.campaign import quasistatic_record  # noqa: E402
from analysis.codehash import DRIVER_VERSION  # noqa: E402
from analysis.io import read_timeseries  # noqa: E402
from analysis.steady import (  # noqa: E402
    MIN_EFFECTIVE_SAMPLES,
    block_sem,
    detect_transient,
    mean_error,
    mean_errors,
    statistical_inefficiency,
    steady_stresses,
)
from analysis.stoprule import StopRule, first_crossing, steady_state  # noqa: E402

#: The default campaign's shear stop rule (config/config.yaml).
RULE = {"precision": 0.05, "strain_steady_min": 2.0, "strain_max": 5.0,
        "strain_transient_min": 1.0}
STRAIN_SAMPLE = 0.02
CHUNK = 0.5
Z = 1.959963984540054


def ar1(rng: np.random.Generator, n: int, g: float) -> np.ndarray:
    """Stationary AR(1) series of unit variance and statistical inefficiency g (samples)."""
    rho = (g - 1.0) / (g + 1.0)
    kicks = rng.normal(0.0, np.sqrt(1.0 - rho**2), n)
    kicks[0] = rng.normal()
    return lfilter([1.0], [1.0, -rho], kicks)


def true_sem(n: int, g: float) -> float:
    """Exact standard error of the mean of n AR(1) samples of unit variance."""
    rho = (g - 1.0) / (g + 1.0)
    lags = np.arange(1, n)
    return float(np.sqrt((1.0 + 2.0 * np.sum((1.0 - lags / n) * rho**lags)) / n))


def pymbar_sem(x: np.ndarray) -> float:
    return float(np.sqrt(statistical_inefficiency(x) * x.var(ddof=1) / x.size))


ESTIMATORS: dict[str, Callable[[np.ndarray], float]] = {
    "pymbar": pymbar_sem,
    "blocking": lambda x: block_sem(x)[0],
    "raw": lambda x: mean_error(x).sem_raw,
    "new": lambda x: mean_error(x).sem,
}


def old_start(x: np.ndarray, earliest: int) -> int:
    """The window start of DRIVER_VERSION 2's stop rule."""
    return max(detect_transient(x), first_crossing(x), earliest)


def settle(x: np.ndarray, start: int) -> int:
    """A candidate start rule not taken: from ``start``, move on by an eighth of the window
    while its first quarter differs from the rest by more than 2 errors (raw errors)."""
    t0, limit = start, 0.5 * (x.size - 1)
    while True:
        window = x[t0:]
        head = max(window.size // 4, 8)
        if window.size - head < 8:
            return t0
        a, b = mean_error(window[:head]), mean_error(window[head:])
        z = (b.mean - a.mean) / np.hypot(a.sem_raw, b.sem_raw)
        if abs(z) <= 2.0 or t0 + head // 2 > limit:
            return t0
        t0 += max(head // 2, 1)


def fmt_cov(z: np.ndarray) -> str:
    z = np.asarray(z, dtype=float)
    return f"{np.mean(np.abs(z) < Z):.3f}"


def section1(rng: np.random.Generator, count: int) -> None:
    print("## 1. fixed windows: error / true (median), variance / true (mean), coverage of "
          "mean +- 1.96 error")
    print(f"{count} series per row; true n_eff = n / g")
    header = f"{'n':>5} {'g':>4} {'n/g':>6} |" + "".join(
        f" {name:>8}: med  var   cov |" for name in ESTIMATORS)
    print(header)
    for n in (100, 200, 400):
        for g in (15, 30, 60):
            exact = true_sem(n, g)
            errors = {name: [] for name in ESTIMATORS}
            means = []
            for _ in range(count):
                x = ar1(rng, n, g)
                means.append(x.mean())
                for name, estimator in ESTIMATORS.items():
                    errors[name].append(estimator(x))
            means_arr = np.asarray(means)
            line = f"{n:5d} {g:4d} {n / g:6.1f} |"
            for name in ESTIMATORS:
                e = np.asarray(errors[name])
                line += (f" {'':>8}  {np.median(e) / exact:4.2f} {np.mean(e**2) / exact**2:4.2f}"
                         f" {fmt_cov(means_arr / e)} |")
            print(line)
    print("three components pooled (mean_errors), innovations correlated with coefficient r, "
          "the same g; coverage of each component's mean +- 1.96 sem (raw: without the "
          "small-sample factor)")
    for n, g in ((200, 15), (200, 30), (200, 60)):
        rho = (g - 1.0) / (g + 1.0)
        cells = []
        for r in (0.0, 0.5, 0.9):
            z_new, z_raw = [], []
            for _ in range(count):
                common = rng.normal(size=n)
                parts = {}
                for q in ("sigma", "N1", "N2"):
                    kicks = np.sqrt(r) * common + np.sqrt(1.0 - r) * rng.normal(size=n)
                    kicks *= np.sqrt(1.0 - rho**2)
                    kicks[0] /= np.sqrt(1.0 - rho**2)
                    parts[q] = lfilter([1.0], [1.0, -rho], kicks)
                for e in mean_errors(parts).values():
                    z_new.append(e.mean / e.sem)
                    z_raw.append(e.mean / e.sem_raw)
            cells.append(f"r = {r}: cov {fmt_cov(np.array(z_new))} "
                         f"(raw {fmt_cov(np.array(z_raw))})")
        print(f"  n {n}, g {g}: " + "; ".join(cells))
    print()


def synthetic(rng: np.random.Generator, g: float, shape: str) -> np.ndarray:
    """A 251-sample series (strain 0-5) of mean 1, 10% AR(1) noise and a start-up shape."""
    strain = STRAIN_SAMPLE * np.arange(251)
    if shape == "stationary":
        mean = np.ones_like(strain)
    elif shape.startswith("exp"):
        mean = 1.0 + 0.3 * np.exp(-strain / float(shape[3:]))
    else:  # overshoot: rise over 0.15, a 20% bump at strain 1.2 of width 0.7
        mean = (1.0 - np.exp(-strain / 0.15)) + 0.2 * np.exp(-(((strain - 1.2) / 0.7) ** 2))
    return mean + 0.1 * ar1(rng, strain.size, g)


def section23(rng: np.random.Generator, count: int) -> None:
    print("## 2-3. window starts on series of 251 samples (strain 0-5), g uniform in 15-60, "
          "10% noise; new estimator on each window")
    print("windows: new rule = from strain 1 (strain_transient_min); crossing = max(first "
          "crossing, strain 1); old = max(Chodera n/g maximum, first crossing, strain 1); "
          "settle = settle(max(first crossing, strain 1)), a candidate not taken")
    print(f"{count} series per shape; cov = coverage of mean +- 1.96 sem; bias = mean - true "
          "(true 1); t0 = mean window start (strain); last column: the old estimator on the "
          "old window")
    names = ("new rule", "crossing", "old", "settle")
    print(f"{'shape':>11} | " + " | ".join(f"{name:>8}: cov    bias   t0" for name in names)
          + " | old+pymbar: cov")
    earliest = int(round(RULE["strain_transient_min"] / STRAIN_SAMPLE))
    for shape in ("stationary", "exp0.3", "exp0.6", "exp1.0", "overshoot"):
        rows: dict[str, list] = {name: [] for name in (*names, "old_all")}
        for _ in range(count):
            x = synthetic(rng, rng.uniform(15, 60), shape)
            crossing = max(first_crossing(x), earliest)
            starts = {"new rule": earliest, "crossing": crossing,
                      "old": old_start(x, earliest), "settle": settle(x, crossing)}
            for name, t0 in starts.items():
                e = mean_error(x[t0:])
                rows[name].append(((e.mean - 1.0) / e.sem, e.mean - 1.0, t0 * STRAIN_SAMPLE))
            w = x[starts["old"]:]
            rows["old_all"].append(((w.mean() - 1.0) / pymbar_sem(w), 0.0, 0.0))
        r = {k: np.asarray(v) for k, v in rows.items()}
        print(f"{shape:>11} | " + " | ".join(
            f"{'':>8}  {fmt_cov(r[name][:, 0])} {r[name][:, 1].mean():+7.4f} "
            f"{r[name][:, 2].mean():4.2f}" for name in names)
            + f" | {fmt_cov(r['old_all'][:, 0]):>15}")
    print()


def old_verdict(strain: np.ndarray, x: np.ndarray) -> tuple[bool, float, float]:
    """DRIVER_VERSION 2's verdict on a series so far: (stop on precision, mean, sem)."""
    earliest = int(np.searchsorted(strain, RULE["strain_transient_min"] * (1 - 1e-9)))
    start = old_start(x, earliest)
    w = x[start:]
    if w.size < 16:
        return False, np.nan, np.nan
    sem = pymbar_sem(w)
    half = w.size // 2
    drift = (w[half:].mean() - w[:half].mean()) / np.hypot(pymbar_sem(w[:half]),
                                                         pymbar_sem(w[half:]))
    ok = (sem <= RULE["precision"] * abs(w.mean())
          and strain[-1] - strain[start] >= RULE["strain_steady_min"] and abs(drift) <= 3.0)
    return bool(ok), float(w.mean()), sem


def section4(rng: np.random.Generator, count: int) -> None:
    print("## 4. the default stop rule, a verdict every 0.5 strain as analysis/jobs.py gives "
          "it: stationary AR(1), g uniform in 15-60, 10% noise")
    print(f"rule: precision {RULE['precision']}, strain_steady_min {RULE['strain_steady_min']}"
          f", strain_max {RULE['strain_max']}, strain_transient_min "
          f"{RULE['strain_transient_min']}, strain_sample {STRAIN_SAMPLE}; new rule: also "
          f"n_eff >= {MIN_EFFECTIVE_SAMPLES} and the blocking plateau")
    strain = STRAIN_SAMPLE * np.arange(251)
    every = int(round(CHUNK / STRAIN_SAMPLE))
    results = {"old": [], "new": []}
    for _ in range(count):
        x = synthetic(rng, rng.uniform(15, 60), "stationary")
        for k in range(every, strain.size + every, every):
            k = min(k, strain.size)
            stop, mean, sem = old_verdict(strain[:k], x[:k])
            if stop or k == strain.size:
                results["old"].append(((mean - 1.0) / sem, stop, strain[k - 1], sem))
                break
        for k in range(every, strain.size + every, every):
            k = min(k, strain.size)
            v = steady_state(strain[:k], x[:k], StopRule(**RULE))
            if v.stop or k == strain.size:
                results["new"].append(((v.mean - 1.0) / v.sem, v.reason == "precision",
                                       strain[k - 1], v.sem))
                break
    print(f"{count} series; coverage of mean +- 1.96 sem at the stop (acceptance: new >= 0.9)")
    for name, rows in results.items():
        r = np.asarray(rows, dtype=float)
        precise = r[:, 1] > 0
        there = (f"coverage there {fmt_cov(r[precise, 0])}, at strain "
                 f"{np.mean(r[precise, 2]):.2f} on average" if precise.any() else "none")
        print(f"  {name}: coverage {fmt_cov(r[:, 0])}; stopped on precision "
              f"{precise.mean():.2f} ({there}), at strain_max {1 - precise.mean():.2f}; "
              f"median relative error {np.median(r[:, 3]):.3f}; rms z "
              f"{np.sqrt(np.mean(r[:, 0] ** 2)):.2f}")
    print()


# --------------------------------------------------------------------------------------------
# The campaign
# --------------------------------------------------------------------------------------------


STRESSES = ("sigma", "N1", "N2")


def _stresses(frame: pd.DataFrame) -> dict[str, np.ndarray]:
    return {"sigma": frame["sigma_xy"].to_numpy(),
            "N1": (frame["sigma_xx"] - frame["sigma_yy"]).to_numpy(),
            "N2": (frame["sigma_yy"] - frame["sigma_zz"]).to_numpy()}


def _new_verdict(frame: pd.DataFrame, attrs: dict) -> tuple[np.ndarray, dict, object]:
    """The new stop rule's verdict on a stored series (its own stop_rule attributes)."""
    strain = frame["strain"].to_numpy()
    x = _stresses(frame)
    rule = StopRule.from_config(attrs["stop_rule"], "stop_rule")
    verdict = steady_state(strain, x["sigma"], rule, companions={"N1": x["N1"], "N2": x["N2"]})
    return strain, x, verdict


def shear_runs(results: Path) -> pd.DataFrame:
    """One row per shear run: keys, the tables' errors, and the post-hoc values of the window
    x estimator combinations (``{q}_{window}_{estimator}``)."""
    flow = pd.read_csv(results / "tables" / "flow.csv")
    rows = []
    for path in sorted((results / "shear").glob("**/stress.h5")):
        frame, attrs = read_timeseries(path)
        nearfield = str(attrs["nearfield"])
        key = {"law": attrs["law"], "nearfield": "mu" if nearfield.startswith("mu")
               else nearfield, "mu": float(nearfield[2:]) if nearfield.startswith("mu") else 0.0,
               "phi": round(float(attrs["phi"]), 6), "rate_G": float(attrs["rate"]),
               "seed": int(attrs["seed"])}
        strain, x, verdict = _new_verdict(frame, attrs)
        table = steady_stresses(frame, verdict.strain_transient)  # the new flow.csv's values
        starts = {"old": int(np.searchsorted(strain, float(attrs["strain_transient"]))),
                  "new": int(np.searchsorted(strain, verdict.strain_transient))}
        starts["settle"] = settle(x["sigma"], starts["new"])
        row = key | {"strain_end": float(strain[-1]), "old_reason": attrs["stop_reason"],
                     "new_rule_ran": "steady_n_eff" in attrs,
                     "old_t0": float(attrs["strain_transient"]),
                     "new_t0": verdict.strain_transient,
                     "sem_reliable": bool(table["sem_reliable"])}
        for window, t0 in starts.items():
            pooled = mean_errors({q: v[t0:] for q, v in x.items()})
            for q, v in x.items():
                w = v[t0:]
                alone = mean_error(w)
                row |= {f"{q}_{window}": alone.mean, f"{q}_{window}_blocking": block_sem(w)[0],
                        f"{q}_{window}_pymbar": pymbar_sem(w),
                        f"{q}_{window}_raw": alone.sem_raw, f"{q}_{window}_alone": alone.sem,
                        f"{q}_{window}_new": pooled[q].sem,
                        f"{q}_{window}_neff": pooled[q].n_eff,
                        f"{q}_{window}_M_over_g": pooled[q].max_lag / pooled[q].g}
        for q in STRESSES:  # the flow table's numbers are these
            assert np.isclose(row[f"{q}_new"], table[q])
            assert np.isclose(row[f"{q}_new_new"], table[f"{q}_sem"])
        rows.append(row)
    runs = pd.DataFrame(rows)
    flow = flow.assign(phi=flow["phi"].round(6))
    keys = ["law", "nearfield", "mu", "phi", "rate_G", "seed"]
    return runs.merge(flow[[*keys, "ordered", "sigma_sem", "N1_sem", "N2_sem"]], on=keys,
                      how="left")


def pairs(runs: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    one = runs[runs["seed"] == 1].set_index(keys)
    two = runs[runs["seed"] == 2].set_index(keys)
    common = one.index.intersection(two.index)
    return one.loc[common].add_suffix("_1").join(two.loc[common].add_suffix("_2"))


def pair_z(p: pd.DataFrame, value: str, error: str) -> np.ndarray:
    return ((p[f"{value}_1"] - p[f"{value}_2"])
            / np.hypot(p[f"{error}_1"], p[f"{error}_2"])).to_numpy(dtype=float)


def describe(z: np.ndarray) -> str:
    z = z[np.isfinite(z)]
    return (f"{np.sqrt(np.mean(z**2)):4.2f} {np.mean(np.abs(z) > Z):4.2f} "
            f"{np.max(np.abs(z)):4.1f}")


#: (column title, value, error) of the seed-pair table: window x estimator.
COMBINATIONS = (
    ("tables (old)", "old", "sem"),
    ("old window, pymbar", "old", "old_pymbar"),
    ("old window, blocking", "old", "old_blocking"),
    ("old window, raw", "old", "old_raw"),
    ("old window, new", "old", "old_new"),
    ("settle, new", "settle", "settle_new"),
    ("new window, alone", "new", "new_alone"),
    ("new rule", "new", "new_new"),
)


def section5(results: Path) -> None:
    name = f"{results.parent.name}/{results.name}"
    print(f"## 5. the campaign {name}: seed pairs (seeds 1 and 2, same law, near-field, phi, "
          "rate; no run ordered)")
    runs = shear_runs(results)
    p = pairs(runs, ["law", "nearfield", "mu", "phi", "rate_G"])
    p = p[~(p["ordered_1"].astype(bool) | p["ordered_2"].astype(bool))]
    print(f"{len(runs)} shear runs, {len(p)} pairs; old stop reasons: "
          + ", ".join(f"{k} {v}" for k, v in runs["old_reason"].value_counts().items())
          + f"; strain reached: median {runs['strain_end'].median():.2f}")
    if runs["new_rule_ran"].all():
        print("the runs were stopped by the new rule (DRIVER_VERSION >= 3): 'old' below is the "
              "window and error the runs recorded")
    else:
        print("the runs were stopped by DRIVER_VERSION 2's rule: the new rule is applied post "
              "hoc to the series as stored (a run it would have sheared on to strain_max ends "
              "where the old rule stopped it)")
    print("windows: old = DRIVER_VERSION 2's (Chodera, first crossing, strain 1); new = the new "
          "rule's (strain_transient_min); settle = the candidate of section 2-3 from there")
    print("errors: pymbar, blocking, raw (one series, no small-sample factor), alone (one "
          "series, dof n_eff / 2), new (sigma, N1, N2 pooled, dof 3 n_eff / 4: the new rule)")
    print("each cell: rms z, fraction beyond 1.96, largest |z| (acceptance: the new rule's rms "
          "within [0.8, 1.25] for each of sigma, N1, N2)")
    print(f"{'':>8} | " + " | ".join(f"{title:>20}" for title, _, _ in COMBINATIONS))
    for q in STRESSES:
        cells = [describe(pair_z(p, f"{q}_{value}", f"{q}_{error}"))
                 for _, value, error in COMBINATIONS]
        print(f"{q:>8} | " + " | ".join(f"{c:>20}" for c in cells))
    ratio = (runs["sigma_new_new"] / runs["sigma_old_pymbar"]).to_numpy()
    print(f"error of sigma, new rule / old stop rule's: median {np.median(ratio):.2f} "
          f"(quartiles {np.quantile(ratio, 0.25):.2f}, {np.quantile(ratio, 0.75):.2f}); "
          f"raw / pymbar on the same window: median "
          f"{np.median(runs['sigma_old_raw'] / runs['sigma_old_pymbar']):.2f}")
    neff = runs["sigma_new_neff"].to_numpy()
    print(f"n_eff (pooled, new window): quartiles {np.quantile(neff, 0.25):.1f}, "
          f"{np.median(neff):.1f}, {np.quantile(neff, 0.75):.1f}; n_eff >= "
          f"{MIN_EFFECTIVE_SAMPLES}: {np.mean(neff >= MIN_EFFECTIVE_SAMPLES):.2f}; "
          f"sem_reliable (sigma, N1 and N2): {runs['sem_reliable'].mean():.2f}; cut M / g: "
          f"median {runs['sigma_new_M_over_g'].median():.2f}")
    shift = runs["new_t0"] - runs["old_t0"]
    print(f"window start, new - old (strain): mean {shift.mean():+.2f}, later in "
          f"{np.mean(shift > 1e-9):.2f} of the runs, earlier in {np.mean(shift < -1e-9):.2f}")
    n_pair = np.minimum(p["sigma_new_neff_1"], p["sigma_new_neff_2"]).to_numpy()
    print("pairs by the smaller n_eff of the two runs (rms z of the new rule, sigma N1 N2):")
    for lo, hi in ((0, 4), (4, 8), (8, 16), (16, np.inf)):
        sel = (n_pair >= lo) & (n_pair < hi)
        if sel.any():
            print(f"  [{lo}, {hi}): {int(sel.sum())} pairs: " + ", ".join(
                f"{q} {np.sqrt(np.mean(pair_z(p, f'{q}_new', f'{q}_new_new')[sel] ** 2)):.2f}"
                for q in STRESSES))
    print()
    quasistatic(results)


def quasistatic(results: Path) -> None:
    table = pd.read_csv(results / "tables" / "quasistatic.csv")
    table = table.assign(phi=table["phi"].round(6))
    rows = []
    for path in sorted((results / "quasistatic").glob("**/stress.h5")):
        frame, attrs = read_timeseries(path)
        _, _, verdict = _new_verdict(frame, attrs)
        record = quasistatic_record(frame, attrs | {"strain_transient": verdict.strain_transient})
        row = {"law": attrs["law"], "phi": round(float(attrs["phi"]), 6),
               "seed": int(attrs["seed"]), "neff": record["sigma_y_neff"],
               "moved": verdict.strain_transient - float(attrs["strain_transient"])}
        for q in ("sigma_y", "N1_y", "N2_y"):
            row[f"{q}_new"], row[f"{q}_new_err"] = record[q], record[f"{q}_err"]
        rows.append(row)
    runs = pd.DataFrame(rows).merge(table, on=["law", "phi", "seed"])
    p = pairs(runs, ["law", "phi"])
    columns = ("sigma_y", "N1_y", "N2_y")
    old = np.concatenate([pair_z(p, q, f"{q}_err") for q in columns])
    new = np.concatenate([pair_z(p, f"{q}_new", f"{q}_new_err") for q in columns])
    print(f"quasi-static: {len(runs)} runs, {len(p)} seed pairs, sigma_y, N1_y and N2_y pooled "
          f"({old.size} pairs; acceptance: the new rule's rms within [0.75, 1.3]); each: rms "
          "z, fraction beyond 1.96, largest |z|")
    print(f"  tables (old): {describe(old)}; new rule post hoc: {describe(new)}")
    for q in columns:
        print(f"  {q}: old {describe(pair_z(p, q, f'{q}_err'))}; new "
              f"{describe(pair_z(p, f'{q}_new', f'{q}_new_err'))}")
    print(f"  n_eff (pooled, new window): quartiles {np.quantile(runs['neff'], 0.25):.1f}, "
          f"{runs['neff'].median():.1f}, {np.quantile(runs['neff'], 0.75):.1f}; window start "
          f"moved by the new rule in {np.mean(np.abs(runs['moved']) > 1e-9):.2f} of the runs")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", nargs="?", default="results/default",
                        help="a campaign's results folder (default results/default)")
    parser.add_argument("--series", type=int, default=400,
                        help="synthetic series per case (default 400)")
    parser.add_argument("--stop-series", type=int, default=1000,
                        help="synthetic series of the stop-rule section 4 (default 1000)")
    parser.add_argument("--seed", type=int, default=18, help="random seed (default 18)")
    parser.add_argument("--skip-synthetic", action="store_true")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    started = time.monotonic()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip() or "unknown"
    # what the numbers depend on: the estimators and this script
    edited = subprocess.run(["git", "diff", "--quiet", "HEAD", "--", "analysis",
                             "bench/error_coverage.py"], cwd=ROOT).returncode != 0
    state = "with uncommitted changes to analysis/ or this script" if edited else "clean"
    print(f"# error coverage; date {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
          f"commit {commit} ({state}); DRIVER_VERSION "
          f"{DRIVER_VERSION}; seed {args.seed}; {args.series} synthetic series per case, "
          f"{args.stop_series} in section 4")
    print()
    if not args.skip_synthetic:
        section1(rng, args.series)
        section23(rng, args.series)
        section4(rng, args.stop_series)
    results = Path(args.results)
    if (results / "tables" / "flow.csv").is_file():
        section5(results)
    else:
        print(f"## 5. no campaign tables under {results.parent.name}/{results.name}: skipped")
    print()
    print(f"# {time.monotonic() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
