"""The plan's time step is the one LAMMPS took when in.shear derived it.

The launcher hands LAMMPS the implicit and adaptive runs' time step from the run's plan
(``analysis.runtime.lammps_time_step``); in.shear used to derive it itself, as
``timestep $(ternary(v_dt_bound<v_dt_strain,v_dt_bound,v_dt_strain):%.10g)`` with
``dt_bound = $(v_dt_factor/v_modulus)`` and ``dt_strain = strain_step_max/rate``, from G and
the rate as the launcher wrote them (10 digits). A last-bit change of the step parts a
chaotic trajectory from the one before, so the two must agree bit for bit: here over the
moduli and rates of the campaigns (G from 1e-6 to 0.3 E*, eta_s gdot / G from 1e-8 to 1).
"""

from __future__ import annotations

import numpy as np
import pytest

from analysis.lammps_plugin import open_lammps
from analysis.runtime import lammps_time_step


@pytest.mark.parametrize("strain_step_max", [1e-3, 1e-2])
def test_plan_time_step_is_the_one_in_shear_derived(strain_step_max: float) -> None:
    rng = np.random.default_rng(20261224)
    moduli = 10.0 ** rng.uniform(-6.0, np.log10(0.3), 400)
    rates_g = 10.0 ** rng.uniform(-8.0, 0.0, 400)
    lmp = open_lammps()
    try:
        lmp.commands_string("units lj\nregion box block 0 1 0 1 0 1\ncreate_box 1 box")
        mismatches = []
        capped = 0
        for modulus, rate_g in zip(moduli, rates_g):
            rate = rate_g * modulus
            for dt_implicit in (2.5, 5.0, 7.0):
                # as the launcher wrote them, and the old in.shear's lines
                lmp.commands_string(f"""
                    variable dt_factor string {dt_implicit}
                    variable modulus string {format(modulus, ".10g")}
                    variable rate string {format(rate, ".10g")}
                    variable dt_bound equal $(v_dt_factor/v_modulus)
                    variable dt_strain equal {strain_step_max}/${{rate}}
                    timestep $(ternary(v_dt_bound<v_dt_strain,v_dt_bound,v_dt_strain):%.10g)
                    """)
                taken = lmp.extract_global("dt")
                planned = lammps_time_step(dt_implicit, modulus, strain_step_max, rate)
                capped += planned < dt_implicit / modulus * (1 - 1e-9)
                if planned != taken:
                    mismatches.append((dt_implicit, modulus, rate, planned, taken))
    finally:
        lmp.close()
    assert not mismatches, mismatches[:5]
    assert 100 < capped < 1100  # both branches of the min are taken
