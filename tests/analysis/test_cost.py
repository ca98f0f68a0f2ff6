"""The cost model recovers hand-computed core-hours; the log reader finds the timings."""

import pytest

from analysis.cost import campaign_core_hours, cost_table
from analysis.io import read_shear_log


def _run(law, phi, rate, dt, seconds=2.0, steps=1000, atoms=200):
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
    )


def test_cost_table_ignores_strain_capped_time_steps():
    runs = [
        _run("power1.5", 0.8, 1e-6, dt=100.0),
        _run("power1.5", 0.8, 1e-7, dt=120.0),
        _run("power1.5", 0.8, 1e-1, dt=1e-3 / 1e-1),  # capped by the strain per step
    ]
    table = cost_table(runs)
    row = table.iloc[0]
    assert row["dt_stiff"] == pytest.approx(110.0)
    assert row["core_s_per_particle_step"] == pytest.approx(2.0 / (1000 * 200))


def test_campaign_core_hours_by_hand():
    costs = cost_table([_run("power1.5", 0.8, 1e-6, dt=100.0)])
    config = {
        "n_particles": 1000,
        "seeds": [1, 2],
        "laws": ["power1.5"],
        "phi": [0.9],  # not measured: takes the nearest measured phi
        "shear": {
            "rate_units": "Estar",
            "rates": [1e-6, 1.0],
            "strain_total": 10,
            "strain_step_max": 1e-3,
        },
        "nearfield": {"law": "power1.5", "ehd_phi": [], "mu": [], "mu_phi": []},
    }
    estimate = campaign_core_hours(costs, config, {("power1.5", 0.8): 0.05})
    c = 2.0 / (1000 * 200)
    slow = 10 / (1e-6 * 100.0) * 1000 * c * 2 / 3600
    fast = 10 / 1e-3 * 1000 * c * 2 / 3600  # dt capped at 1e-3 / rate
    assert estimate["core_hours"].tolist() == pytest.approx([slow, fast])


def test_read_shear_log(tmp_path):
    log = tmp_path / "lammps.log"
    log.write_text(
        "shear: time step 21.248 eta_s/E*, strain per step 1.888e-05\n"
        "Loop time of 4.5 on 1 procs for 5000 steps with 200 atoms\n"
        "Loop time of 1.5 on 1 procs for 1000 steps with 200 atoms\n"
    )
    run = read_shear_log(log)
    assert (run.dt, run.loop_seconds, run.steps, run.atoms) == (21.248, 6.0, 6000, 200)
