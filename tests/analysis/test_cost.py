"""The cost model recovers hand-computed core-hours; its stop-rule estimate matches the rule;
the log reader finds the timings of a chunked run."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy.signal import lfilter

from analysis.cost import (
    campaign_core_hours,
    cost_table,
    dynamic_rate_for_error,
    dynamic_yield_core_seconds,
    flow_points,
    nearest_measured,
    per_law_and_stage,
    quasistatic_core_hours,
    quasistatic_table,
    relative_std,
    shear_table,
    stop_strain,
    where_the_hours_go,
)
from analysis.io import read_shear_log
from analysis.runtime import ADAPT_STEPS_B, QS_ITERATIONS_N_EXPONENT
from analysis.stoprule import StopRule, steady_state

C = 2.0 / (1000 * 200)  # core-s per particle-step of the synthetic runs


def _run(law, phi, rate, dt, seconds=2.0, steps=1000, atoms=200, **extra):
    return dict(
        law=law,
        phi=phi,
        rate_Estar=rate,
        dt=dt,
        loop_seconds=seconds,
        steps=steps,
        atoms=atoms,
        procs=1,
        strain_step_max=1e-3,
        **extra,
    )


def _shear_run(law="power1.5", nearfield="none", phi=0.8, rate_G=1e-4, G=0.05, dt=100.0,
               seconds=2.0, transient=1.0, tau=0.2, rel_std=0.1, stop="precision"):
    return _run(law, phi, rate_G * G, dt, seconds=seconds, nearfield=nearfield, rate_G=rate_G,
                n_particles=200, strain_transient=transient, correlation_strain=tau,
                rel_std=rel_std, strain_total=5.0, stop_reason=stop)


def _config(**shear):
    return {
        "n_particles": 20000,
        "seeds": [1, 2],
        "laws": ["power1.5"],
        "phi": [0.9],  # not measured: takes the nearest measured phi
        "shear": {
            "rate_units": "G",
            "rates": [1e-5],
            "strain_max": 100,
            "strain_steady_min": 10,
            "precision": 0.01,
            "strain_restart": None,
            "strain_sample": 0.05,
            "strain_step_max": 1e-3,
        } | shear,
        "nearfield": {"law": "power1.5", "ehd_phi": [0.8], "mu": [], "mu_phi": []},
        "quasistatic": {"dgamma": 5e-4, "precision": 0.02, "strain_steady_min": 1,
                        "strain_max": 5, "strain_restart": 0.1},
    }


# ---- time step and cost per particle-step


def test_cost_table_ignores_strain_capped_time_steps():
    runs = [
        _run("power1.5", 0.8, 1e-6, dt=100.0),
        _run("power1.5", 0.8, 1e-7, dt=120.0),
        _run("power1.5", 0.8, 1e-1, dt=1e-3 / 1e-1),  # capped by the strain per step
    ]
    table = cost_table(runs)
    row = table.iloc[0]
    assert row["dt_stiff"] == pytest.approx(110.0)
    assert row["core_s_per_particle_step"] == pytest.approx(C)


def test_shear_table_means_over_seeds_and_keeps_rates_apart():
    runs = [
        _shear_run(rate_G=1e-4, transient=1.0, tau=0.2, rel_std=0.1),
        _shear_run(rate_G=1e-4, transient=2.0, tau=0.4, rel_std=0.2, seconds=4.0,
                   stop="strain_max"),
        _shear_run(rate_G=1e-1, dt=1e-3 / (1e-1 * 0.05), seconds=8.0),  # capped
    ]
    table = shear_table(runs).set_index("rate_G")
    slow = table.loc[1e-4]
    assert slow["n_seeds"] == 2
    assert slow["strain_transient"] == pytest.approx(1.5)
    assert slow["correlation_strain"] == pytest.approx(0.3)
    assert slow["rel_std"] == pytest.approx(math.sqrt((0.1**2 + 0.2**2) / 2))  # r^2 averaged
    assert slow["core_s_per_particle_step"] == pytest.approx(1.5 * C)  # median of 1x, 2x
    assert slow["n_strain_max"] == 1
    assert table["dt_stiff"].tolist() == pytest.approx([100.0, 100.0])  # the uncapped dt
    assert table.loc[1e-1, "core_s_per_particle_step"] == pytest.approx(4 * C)


def test_shear_table_all_capped_takes_the_largest_dt():
    runs = [_shear_run(rate_G=1e-1, dt=0.2), _shear_run(rate_G=1e-2, dt=2.0)]
    runs = [r | {"rate_Estar": 1e-3 / r["dt"]} for r in runs]  # both capped
    assert shear_table(runs)["dt_stiff"].tolist() == [2.0, 2.0]


def test_nearest_measured_falls_back_on_nearfield_phi_and_rate():
    table = shear_table([
        _shear_run(nearfield="none", phi=0.7, rate_G=1e-4, tau=0.1),
        _shear_run(nearfield="none", phi=0.8, rate_G=1e-4, tau=0.2),
        _shear_run(nearfield="none", phi=0.8, rate_G=1e-1, tau=0.3),
        _shear_run(nearfield="ehd", phi=0.8, rate_G=1e-4, tau=0.4),
    ])
    assert nearest_measured(table, "power1.5", "ehd", 0.9, 1e-5)["correlation_strain"] == 0.4
    assert nearest_measured(table, "power1.5", "mu0.1", 0.9, 1e-5)["correlation_strain"] == 0.2
    assert nearest_measured(table, "power1.5", "none", 0.72, 1e-5)["correlation_strain"] == 0.1
    assert nearest_measured(table, "power1.5", "none", 0.8, 0.05)["correlation_strain"] == 0.3
    with pytest.raises(KeyError):
        nearest_measured(table, "power3", "none", 0.8, 1e-4)


# ---- the stop-rule estimate


def test_relative_std_of_the_steady_window():
    strain = np.arange(6.0)
    sigma = np.array([10.0, 10.0, 1.0, 3.0, 1.0, 3.0])  # transient at strain 2
    assert relative_std(strain, sigma, 2.0) == pytest.approx(np.std([1, 3, 1, 3], ddof=1) / 2)
    assert np.isnan(relative_std(strain, sigma, np.nan))
    assert np.isnan(relative_std(strain, sigma, 5.0))  # one sample


def test_stop_strain_by_hand():
    def rule(steady_min: float, strain_max: float, **extra: float) -> StopRule:
        return StopRule(0.01, steady_min, strain_max, **extra)

    # tau r^2 (N_m / N) / p^2 = 0.5 * 0.04 * (200/200) / 1e-4 = 200 steady strain units
    assert stop_strain(2.0, 0.5, 0.2, 200, 200, rule(10, 1000)) == pytest.approx(202.0)
    # 50x the particles: 50x less
    assert stop_strain(2.0, 0.5, 0.2, 200, 10000, rule(1, 1000)) == pytest.approx(6.0)
    # at least strain_steady_min after the transient, at most strain_max
    assert stop_strain(2.0, 0.5, 0.2, 200, 10000, rule(10, 1000)) == pytest.approx(12.0)
    assert stop_strain(2.0, 0.5, 0.2, 200, 200, rule(10, 100)) == pytest.approx(100.0)
    # the rule checks every 5 strain units
    assert stop_strain(2.0, 0.5, 0.2, 200, 10000, rule(10, 1000), check=5) == pytest.approx(15)
    # the correlation strain is at least the target's sample spacing
    assert stop_strain(0.0, 0.01, 0.2, 200, 200, rule(0, 1e4), spacing=0.05) == pytest.approx(
        20.0)
    # unknown statistics: to strain_max
    assert stop_strain(np.nan, 0.5, 0.2, 200, 200, rule(10, 100)) == 100.0
    # the target's strain_transient_min holds a short measured transient back
    held = rule(1, 1000, strain_transient_min=2.0)
    assert stop_strain(1.5, 0.5, 0.2, 200, 10000, held) == pytest.approx(6.0)
    assert stop_strain(2.5, 0.5, 0.2, 200, 10000, held) == pytest.approx(6.5)


def test_stop_strain_predicts_where_the_stop_rule_stops(rng):
    """An AR(1) stress series (tau, r known) is stopped by the rule near the estimate."""
    rho, spacing, mean, sd, precision = 0.9, 0.01, 1.0, 0.1, 0.01
    tau = (1 + rho) / (1 - rho) * spacing  # g dgamma
    predicted = stop_strain(0.0, tau, sd / mean, 1, 1, StopRule(precision, 0.0, 1e9))  # 19 units
    stops = []
    for _ in range(5):
        n = int(4 * predicted / spacing)
        kicks = rng.normal(0.0, sd * np.sqrt(1 - rho**2), n)
        kicks[0] = rng.normal(0.0, sd)
        sigma = mean + lfilter([1.0], [1.0, -rho], kicks)
        strain = spacing * np.arange(n)
        for end in range(int(0.25 / spacing), n, int(0.5 / spacing)):
            verdict = steady_state(strain[:end], sigma[:end], StopRule(precision, 0.0, 1e9))
            if verdict.converged:
                stops.append(strain[end - 1])
                break
    assert len(stops) == 5
    assert np.median(stops) == pytest.approx(predicted, rel=0.35)


# ---- the target's shear runs


def test_campaign_core_hours_by_hand():
    measured = shear_table([
        _shear_run(phi=0.8, rate_G=1e-4, transient=1.0, tau=0.5, rel_std=0.4),
        _shear_run(phi=0.8, rate_G=1e-1, dt=1e-3 / (1e-1 * 0.05), transient=1.0, tau=0.5,
                   rel_std=0.4),
    ])
    moduli = {("power1.5", 0.8): 0.05}
    config = _config(rates=[1.0, 1e-5])
    estimate = campaign_core_hours(measured, config, moduli)
    # the plain curve at phi 0.9 and the EHD curve (not measured: the plain runs) at 0.8
    assert estimate[["nearfield", "phi"]].drop_duplicates().values.tolist() == [
        ["none", 0.9], ["ehd", 0.8]]
    # steady strain 0.5 * 0.16 * (200/20000) / 1e-4 = 8 < 10: transient + 10
    assert estimate["strain"].tolist() == pytest.approx([11.0] * 4)
    fast_dt = 1e-3 / (1.0 * 0.05)  # capped at strain_step_max / rate
    fast = 11.0 / (0.05 * fast_dt) * 20000 * C * 2 / 3600
    slow = 11.0 / (1e-5 * 0.05 * 100.0) * 20000 * C * 2 / 3600
    assert estimate["core_hours"].tolist() == pytest.approx([fast, slow, fast, slow])
    upper = campaign_core_hours(measured, config, moduli, upper=True)
    assert upper["core_hours"].tolist() == pytest.approx(
        [h * 100 / 11 for h in (fast, slow, fast, slow)])


def test_campaign_core_hours_takes_the_time_step_of_the_nearest_rate():
    """dt_stiff grows as the rate falls: each rate takes the step measured nearest to it."""
    measured = shear_table([
        _shear_run(rate_G=1e-2, dt=1.0),
        _shear_run(rate_G=1e-3, dt=4.0),
        _shear_run(rate_G=1e-4, dt=16.0),
    ])
    assert measured["dt_stiff"].tolist() == [4.0] * 3  # the median, not used for these
    config = _config(rates=[1e-3, 1e-5], strain_steady_min=0, strain_max=1000)
    config["nearfield"]["ehd_phi"] = []
    estimate = campaign_core_hours(measured, config, {("power1.5", 0.8): 0.05}, upper=True)
    steps = [1000 / (1e-3 * 0.05 * 4.0), 1000 / (1e-5 * 0.05 * 16.0)]
    assert estimate["steps"].tolist() == pytest.approx(steps)


def test_campaign_core_hours_extrapolates_the_adaptive_steps_per_strain():
    """A point whose nearest measured run took the adaptive step takes its steps per strain
    unit, times the size factor and (rate_G / measured rate_G)^-ADAPT_STEPS_B; its first dt
    is no stiffness step (dt_stiff comes from the fixed-step runs)."""
    adaptive = _shear_run(rate_G=1e-6, dt=5.0e4) | {"integrator": "adaptive",
                                                    "steps_per_strain": 5000.0}
    measured = shear_table([_shear_run(rate_G=1e-4, dt=16.0), adaptive])
    assert measured["dt_stiff"].tolist() == [16.0, 16.0]
    config = _config(rates=[1e-4, 1e-7], strain_steady_min=0, strain_max=1000)
    config["nearfield"]["ehd_phi"] = []
    estimate = campaign_core_hours(measured, config, {("power1.5", 0.8): 0.05}, upper=True,
                                   adaptive_size_factor=2.0)
    slow = 1000 * 5000.0 * 2.0 * 10.0 ** ADAPT_STEPS_B
    assert estimate["steps"].tolist() == pytest.approx([1000 / (1e-4 * 0.05 * 16.0), slow])


def test_campaign_core_hours_takes_the_adaptive_step_where_a_target_may_and_it_is_cheaper():
    """A target with integrator adaptive at a rate whose nearest measured run took forward
    Euler: the cheaper of Euler extrapolated (steps grow as 1 / rate) and the adaptive step
    extrapolated from the nearest measured adaptive run."""
    adaptive = _shear_run(rate_G=1e-5, dt=5.0e3) | {"integrator": "adaptive",
                                                    "steps_per_strain": 2000.0}
    measured = shear_table([_shear_run(rate_G=1e-6, dt=100.0), adaptive])
    config = _config(rates=[1e-7], strain_steady_min=0, strain_max=1000, integrator="adaptive")
    config["nearfield"]["ehd_phi"] = []
    estimate = campaign_core_hours(measured, config, {("power1.5", 0.8): 0.05}, upper=True)
    euler = 1000 / (1e-7 * 0.05 * 100.0)
    adapted = 1000 * 2000.0 * 100.0 ** ADAPT_STEPS_B
    assert adapted < euler
    assert estimate["steps"].tolist() == pytest.approx([adapted])
    # a target that keeps forward Euler keeps its extrapolation
    fixed = campaign_core_hours(measured, _config(rates=[1e-7], strain_steady_min=0,
                                                  strain_max=1000, integrator="euler")
                                | {"nearfield": config["nearfield"]},
                                {("power1.5", 0.8): 0.05}, upper=True)
    assert fixed["steps"].tolist() == pytest.approx([euler])


def test_campaign_core_hours_precision_sets_the_strain():
    measured = shear_table([_shear_run(transient=2.0, tau=1.0, rel_std=1.0)])
    config = _config(precision=0.02, strain_steady_min=1, strain_restart=5.0)
    # 1.0 * 1.0 * 0.01 / 4e-4 = 25 after a transient of 2: 27, checked at 30
    estimate = campaign_core_hours(measured, config, {("power1.5", 0.8): 0.05})
    assert estimate["strain"].tolist() == pytest.approx([30.0, 30.0])


def test_flow_points_names_friction_as_the_workflow():
    config = _config()
    config["nearfield"] |= {"mu": [0.01, 0.5], "mu_phi": [0.8]}
    assert [p[1] for p in flow_points(config)] == ["none", "ehd", "mu0.01", "mu0.5"]


# ---- the target's quasi-static runs


def _qs_run(law="power1.5", phi=0.8, seconds=40.0, iterations=2000, steps=100, **extra):
    return dict(law=law, phi=phi, n_particles=200, seconds=seconds, iterations=iterations,
                steps=steps, dgamma=1e-3, strain_transient=0.2, correlation_strain=0.05,
                rel_std=0.5, strain_total=0.1, stop_reason="precision") | extra


def test_quasistatic_table_by_hand():
    table = quasistatic_table([_qs_run(), _qs_run(seconds=120.0, iterations=4000, rel_std=1.0)])
    row = table.iloc[0]
    assert row["core_s_per_particle_iteration"] == pytest.approx(
        np.median([40 / (200 * 2000), 120 / (200 * 4000)]))
    assert row["iterations_per_step"] == pytest.approx(6000 / 200)
    assert row["iterations_per_strain"] == pytest.approx(30 / 1e-3)
    assert row["rel_std"] == pytest.approx(math.sqrt(0.625))
    assert row["seconds"] == pytest.approx(160.0)


def test_quasistatic_core_hours_by_hand():
    measured = quasistatic_table([_qs_run()])
    config = _config()
    estimate = quasistatic_core_hours(measured, config)
    # steady: max(0.05, 5e-4) * 0.25 * (200/20000) / 4e-4 = 0.3125 < 1: 0.2 + 1 = 1.2
    assert estimate["strain"].tolist() == pytest.approx([1.2])
    per_step = 20 * 100 ** QS_ITERATIONS_N_EXPONENT  # 2000 iterations in 100 steps at N = 200
    seconds = 20000 * (40 / (200 * 2000)) * per_step * (1.2 / 5e-4) * 2
    assert estimate["iterations_per_step"].tolist() == pytest.approx([per_step])
    assert estimate["core_hours"].tolist() == pytest.approx([seconds / 3600])
    upper = quasistatic_core_hours(measured, config, upper=True)
    assert upper["core_hours"].tolist() == pytest.approx([seconds / 3600 * 5 / 1.2])
    # twice the step: half the steps, the same iterations per step
    config["quasistatic"]["dgamma"] = 1e-3
    assert quasistatic_core_hours(measured, config, upper=True)["core_hours"].tolist() == (
        pytest.approx([seconds / 3600 * 5 / 1.2 / 2]))


def test_where_the_hours_go_and_per_law():
    shear = pd.DataFrame({
        "law": ["a", "a", "b", "a"], "nearfield": ["none", "none", "none", "ehd"],
        "rate_G": [1e-1, 1e-5, 1e-5, 1e-5], "core_hours": [1.0, 10.0, 20.0, 5.0],
    })
    qs = pd.DataFrame({"law": ["a", "b"], "core_hours": [3.0, 1.0]})
    where = where_the_hours_go(shear, qs)
    assert where["stage"].tolist() == ["quasi-static", "rate_G 1e-01", "rate_G 1e-05"]
    assert where["core_hours"].tolist() == [4.0, 1.0, 35.0]
    assert where["share"].sum() == pytest.approx(1.0)
    table = per_law_and_stage(shear, qs)
    assert table.loc["a"].tolist() == [3.0, 11.0, 5.0, 19.0]
    assert table.loc["b"].tolist() == [1.0, 20.0, 0.0, 21.0]


# ---- the yield stress by the dynamic route


def test_dynamic_rate_for_error_solves_the_hb_excess():
    k, m, G, err = 2.0, 0.5, 0.04, 1e-3
    x = dynamic_rate_for_error(k, m, G, err)
    assert k * (x * G) ** m == pytest.approx(err)
    assert x == pytest.approx((err / k) ** 2 / G)
    assert np.isnan(dynamic_rate_for_error(np.nan, m, G, err))
    assert np.isnan(dynamic_rate_for_error(k, -0.5, G, err))


def test_dynamic_yield_core_seconds_by_hand():
    # 2 seeds, each to a relative error sqrt(2) * 1e-3 / 0.1: steady strain
    # 0.2 * 0.3^2 / (2e-4) = 90, after a transient of 1
    seconds, strain = dynamic_yield_core_seconds(
        x_star=1e-6, G=0.05, err=1e-3, sigma=0.1, n_particles=200, n_seeds=2, dt_stiff=100.0,
        core_s_per_particle_step=C, correlation_strain=0.2, rel_std=0.3, transient=1.0,
        strain_steady_min=2.0)
    assert strain == pytest.approx(91.0)
    assert seconds == pytest.approx(91.0 / (1e-6 * 0.05 * 100.0) * 200 * C * 2)
    assert np.isnan(dynamic_yield_core_seconds(np.nan, 0.05, 1e-3, 0.1, 200, 2, 100.0, C, 0.2,
                                               0.3, 1.0, 2.0)[0])
    assert np.isnan(dynamic_yield_core_seconds(1e-6, 0.05, 1e-3, 0.1, 200, 2, 100.0, C, np.nan,
                                               0.3, 1.0, 2.0)[0])


# ---- logs


def test_read_shear_log(tmp_path):
    log = tmp_path / "lammps.log"
    log.write_text(
        "shear: time step 21.248 eta_s/E*, strain per step 1.888e-05\n"
        "Loop time of 4.5 on 1 procs for 5000 steps with 200 atoms\n"
        "Loop time of 1.5 on 1 procs for 1000 steps with 200 atoms\n"
    )
    run = read_shear_log(log)
    assert (run.dt, run.loop_seconds, run.steps, run.atoms) == (21.248, 6.0, 6000, 200)


def test_read_shear_log_of_a_chunked_run(tmp_path):
    """The log as analysis/jobs.py writes it: a set-up run 0, then chunks with progress."""
    log = tmp_path / "lammps.log"
    log.write_text(
        "Loop time of 9.71e-07 on 1 procs for 0 steps with 64 atoms\n"
        "shear: time step 221.601 eta_s/E*, strain per step 1.000e-03\n"
        "Loop time of 0.0107607 on 1 procs for 500 steps with 64 atoms\n"
        "progress: strain 0.500 of at most 2, sigma_xy 7.1796e-03, steady from 0.00, error "
        "9.3% (target 5.0%), wall 0.0 s, at most 0 s left\n"
        "Loop time of 0.0103109 on 2 procs for 500 steps with 64 atoms\n"
        "shear: done, 1000 steps, stopped by precision\n"
    )
    run = read_shear_log(log)
    assert run.dt == 221.601
    assert run.steps == 1000
    assert run.loop_seconds == pytest.approx(0.0107607 + 0.0103109 + 9.71e-07)
    assert (run.atoms, run.procs) == (64, 2)
