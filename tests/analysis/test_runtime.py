"""Runtime estimates: time limits, checkpoint spacing, and the stiffness they start from."""

from __future__ import annotations

import json

import h5py
import pytest

from analysis import runtime

CONFIG = {
    "n_particles": 200,
    "shear": {"fphi": 0.01, "dt_safety": 0.5, "dt_implicit": 5.0, "strain_step_max": 1e-3,
              "strain_max": 5.0},
    "quasistatic": {"strain_max": 3.0, "dgamma": 1e-3},
}


@pytest.fixture
def modulus_file(tmp_path):
    path = tmp_path / "modulus.json"
    path.write_text(json.dumps({"G": 0.02, "seeds": [
        {"seed": 1, "dt_stable_fphi1": 0.4}, {"seed": 2, "dt_stable_fphi1": 0.5}]}))
    return path


def test_time_step_is_the_bound_or_the_strain_cap():
    assert runtime.shear_time_step(10.0, 0.5, 1e-3, 1e-2) == pytest.approx(0.1)  # the cap
    assert runtime.shear_time_step(0.1, 0.5, 1e-3, 1e-5) == pytest.approx(0.05)  # the bound


def test_start_stability_of_a_packing_and_of_a_previous_run(modulus_file, tmp_path):
    # a packing: its seed's bound at fphi = 1, over the campaign's fphi
    dt = runtime.shear_job_time_step(CONFIG, 1e-6, 2, modulus_file)
    assert dt == pytest.approx(0.5 * 0.5 / 0.01)
    # a chained rate: the end state of the run before
    previous = tmp_path / "stress.h5"
    with h5py.File(previous, "w") as handle:
        handle.attrs["dt_stable_end"] = 3.0
    assert runtime.shear_job_time_step(CONFIG, 1e-6, 2, modulus_file, previous) == 1.5


def test_implicit_time_step_is_a_multiple_of_eta_s_over_G(modulus_file, tmp_path):
    # G dt / eta_s = dt_implicit, from the modulus alone (no stability bound), or the cap
    assert runtime.shear_job_time_step(CONFIG, 1e-6, 2, modulus_file, integrator="implicit") \
        == pytest.approx(5.0 / 0.02)
    assert runtime.shear_job_time_step(CONFIG, 1e-2, 2, modulus_file, integrator="implicit") \
        == pytest.approx(1e-3 / 1e-2)
    # and the implicit step's cost per particle-step, with its CG iterations
    euler = runtime.shear_seconds(200, 5.0, 1e-6, 250.0, nearfield=False)
    implicit = runtime.shear_seconds(200, 5.0, 1e-6, 250.0, nearfield=False, integrator="implicit")
    assert implicit - runtime.START_SECONDS == pytest.approx(
        (euler - runtime.START_SECONDS) * runtime.SHEAR_PARTICLE_STEP_IMPLICIT
        / runtime.SHEAR_PARTICLE_STEP)


def test_implicit_integrator_only_where_its_step_is_four_times_eulers(modulus_file, tmp_path):
    config = {**CONFIG, "shear": {**CONFIG["shear"], "integrator": "euler",
                                  "law_integrator": {"power5": "implicit"}}}
    choose = runtime.shear_integrator
    # Euler's step 0.5 x 0.5 / 0.01 = 25, the implicit one 5 / 0.02 = 250: 10x
    assert choose(config, "power5", "none", 1e-6, 2, modulus_file) == "implicit"
    assert choose(config, "power1.5", "none", 1e-6, 2, modulus_file) == "euler"
    assert choose(config, "power5", "ehd", 1e-6, 2, modulus_file) == "euler"
    # a stiffer start (previous run's end state): Euler's step 0.5 x 100 = 50, 5x: still
    previous = tmp_path / "stress.h5"
    with h5py.File(previous, "w") as handle:
        handle.attrs["dt_stable_end"] = 100.0
    assert choose(config, "power5", "none", 1e-6, 2, modulus_file, previous) == "implicit"
    # a softer one, Euler's step 0.5 x 200 = 100, only 2.5x: forward Euler
    with h5py.File(previous, "w") as handle:
        handle.attrs["dt_stable_end"] = 200.0
    assert choose(config, "power5", "none", 1e-6, 2, modulus_file, previous) == "euler"
    # both capped by strain_step_max at a high rate: no gain, forward Euler
    assert choose(config, "power5", "none", 1e-2, 2, modulus_file) == "euler"


def test_adaptive_integrator_where_it_is_expected_cheapest(modulus_file):
    """integrator adaptive: each run takes the cheapest expected of the three. G = 0.02, so
    eta_s gdot / G = rate / 0.02. Per strain unit: euler 1 / (rate 25) steps, implicit
    1 / (rate 250), adaptive ADAPT_A x^-ADAPT_B (at least 1 / strain_step_max = 1000)."""
    config = {**CONFIG, "shear": {**CONFIG["shear"], "integrator": "adaptive",
                                  "law_integrator": {}, "adapt_tol": 1e-3}}
    choose = runtime.shear_integrator
    # x = 1e-2: every step capped at 1000 per strain unit, the adaptive one dearest per step
    assert choose(config, "power5", "none", 2e-4, 2, modulus_file) == "euler"
    # x = 1e-7: implicit 2e6 steps per strain unit, adaptive about 13,300
    assert choose(config, "power5", "none", 2e-9, 2, modulus_file) == "adaptive"
    assert runtime.adaptive_steps_per_strain(1e-7, 1e-3) == pytest.approx(
        runtime.ADAPT_STEPS_A * 1e7 ** runtime.ADAPT_STEPS_B)
    assert runtime.adaptive_steps_per_strain(1e-2, 1e-3) == 1000.0
    # no near-field drag with it
    assert choose(config, "power5", "ehd", 2e-9, 2, modulus_file) == "euler"
    # and its plan carries the tolerance and the first step's factor
    plan = runtime.shear_plan({**config, "jobs": {"checkpoint_minutes": 10},
                               "shear": {**config["shear"], "strain_restart": 0.5}},
                              "power5", "none", 1e-7, "G", 2, modulus_file)
    assert (plan.integrator, plan.adapt_tol, plan.dt_factor) == ("adaptive", 1e-3, 5.0)


def test_missing_stability_names_the_file_and_the_remedy(tmp_path):
    old = tmp_path / "modulus.json"
    old.write_text(json.dumps({"G": 0.02, "seeds": [{"seed": 1}]}))
    with pytest.raises(ValueError, match=r"modulus\.json records no stability bound.*seed 1"
                                         r".*--forcerun statics"):
        runtime.packing_stability(old, 1)
    previous = tmp_path / "stress.h5"
    with h5py.File(previous, "w"):
        pass
    with pytest.raises(ValueError, match=r"stress\.h5 records no dt_stable_end"):
        runtime.end_stability(previous)


def test_shear_seconds_count_the_steps_to_strain_max():
    slow = runtime.shear_seconds(200, 5.0, 1e-4, 0.5, nearfield=False)
    steps = 5.0 / (1e-4 * 0.5)
    assert slow == pytest.approx(runtime.START_SECONDS + steps * 200 * runtime.SHEAR_PARTICLE_STEP)
    assert runtime.shear_seconds(200, 5.0, 1e-4, 0.5, nearfield=True) > slow


def test_quasistatic_iterations_grow_with_stiffness_contrast_and_size(modulus_file):
    soft = runtime.quasistatic_iterations(200, 0.02, 10.0)
    stiff = runtime.quasistatic_iterations(200, 0.02, 1.0)
    assert stiff > soft
    assert runtime.quasistatic_iterations(1600, 0.02, 1.0) == pytest.approx(2 * stiff)
    assert runtime.quasistatic_job_seconds(CONFIG, 1, modulus_file) > runtime.START_SECONDS


def test_time_limit_grows_with_the_attempt():
    first = runtime.time_limit_minutes(600.0, 1, factor=3, margin_minutes=10)
    assert first == 10 + 30
    assert runtime.time_limit_minutes(600.0, 2, factor=3, margin_minutes=10) == 2 * first
    # at least a minute, and still growing with the attempt
    assert [runtime.time_limit_minutes(1.0, k, factor=0.01, margin_minutes=0)
            for k in (1, 2, 3)] == [1, 2, 3]


@pytest.mark.parametrize("seconds, expected", [(60.0, 0.5), (1200.0, 0.25), (48000.0, 0.5 / 128)])
def test_chunks_halve_until_one_takes_at_most_checkpoint_minutes(seconds, expected):
    chunk = runtime.chunk_strain(5.0, seconds, 0.5, checkpoint_minutes=1.0)
    assert chunk == pytest.approx(expected)
    assert chunk / 5.0 * seconds <= 60.0
