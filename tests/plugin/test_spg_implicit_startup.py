"""Start-up shear of the stiff laws with the implicit integrator against forward Euler.

The acceptance of the implicit step (`fix spg/overdamped integrator implicit`): from the
same start, the shear stress over the first 0.2 strain units at eta_s gdot / G = 1e-4 stays
within 1% (of its largest value) of forward Euler's at a quarter of the campaign's
dt_safety (0.125 x the stability bound), at the campaign's implicit step G dt / eta_s =
shear.dt_implicit and at half of it. The packings: N = 200 at phi = 0.70, relaxed for the
law itself (n = 5, and the piecewise law); G from a quasi-static shear of 1e-4 of that
packing. Two starts: at rest (the packing), where the contacts are soft and Euler's bound
is larger than the implicit step; and flowing, the steady shear at ten times the rate (the
start of a campaign run with chain_rates), whose stiffened contacts put the implicit step
at more than four times Euler's stability bound (eight times the step Euler runs at).

Each sample is labelled as in.shear labels it: the forces of step n are computed after n
steps of the non-affine motion in the box of n - 1 affine steps (fix deform moves the box
at the end of a step), and the sample's strain is the midpoint, n - 1/2 steps. Either end
is a step off for one of the two parts, and at the implicit step, 90x forward Euler's
reference step, one step shows: from the flowing start, at G dt = 5, the deviation is 1.5%
(n = 5) and 1.2% (piecewise) labelled n - 1, where the relaxation leads, and 1.8% and 1.7%
labelled n, where it lags; 0.5% and 0.5% at the midpoint. From rest, where the loading
follows the box, the midpoint costs up to 0.1% (measured 0.2% and 0.7% there).
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from spg_lammps import run_lmp, start

from analysis.lammps_plugin import open_lammps, repo_root

pytestmark = pytest.mark.slow

LAWS = {"power5": "power 5", "piecewise": "piecewise"}
RATE_G = 1e-4
STRAIN = 0.2
SHEAR = yaml.safe_load((repo_root() / "config" / "config.yaml").read_text())["shear"]
DT_IMPLICIT = SHEAR["dt_implicit"]  # G dt / eta_s
DT_SAFETY = SHEAR["dt_safety"]
STRAIN_STEP_MAX = SHEAR["strain_step_max"]
FPHI = 0.01


@pytest.fixture(scope="module")
def states(packing, tmp_path_factory):
    """Per law: its G (E*) and the data files of the two start states, "rest" (the packing
    relaxed for the law) and "flowing" (its steady shear at eta_s gdot / G = 1e-3, 1.5 strain
    units, the start of the campaign's runs at 1e-4 with chain_rates)."""
    folder = tmp_path_factory.mktemp("startup")
    cache: dict[str, tuple] = {}

    def get(law: str):
        if law not in cache:
            lmp = open_lammps()
            try:
                start(lmp, packing(200, phi=0.70, seed=3).datafile, LAWS[law])
                lmp.commands_string("""
                    change_box all triclinic
                    min_style cg
                    minimize 0 1e-14 20000 200000
                    """)
                rest = folder / f"{law}_rest.data"
                lmp.command(f"write_data {rest}")
                sxy0 = -lmp.numpy.extract_compute("press", 0, 1)[3]
                lmp.commands_string("""
                    change_box all xy delta $(1e-4*ly) remap units box
                    minimize 0 1e-14 20000 200000
                    """)
                modulus = float((-lmp.numpy.extract_compute("press", 0, 1)[3] - sxy0) / 1e-4)
            finally:
                lmp.close()
            assert modulus > 0
            cache[law] = (modulus, {"rest": rest, "flowing": preshear(rest, law, modulus)})
        return cache[law]

    return get


def setup(lmp, datafile, law: str) -> float:
    """Read ``datafile`` with pair spg ``law``; the stability bound of forward Euler."""
    lmp.commands_string(f"""
        units lj
        atom_style sphere
        boundary p p p
        atom_modify map array
        pair_style spg {LAWS[law]}
        read_data {datafile}
        pair_coeff * *
        neighbor 0.3 bin
        neigh_modify delay 0 every 1 check yes
        compute pv all pressure NULL virial
        variable sxy equal -c_pv[4]
        thermo 0
        fix probe all spg/overdamped safety 1 fphi {FPHI}
        run 0 post no
        """)
    bound = lmp.extract_fix("probe", 0, 0)
    lmp.command("unfix probe")
    return bound


def preshear(rest, law: str, modulus: float) -> object:
    """Steady shear at 10 RATE_G from ``rest`` with forward Euler (0.5 x its bound, renewed
    every 0.05 strain units as the contacts stiffen); the end state's data file."""
    rate = 10 * RATE_G * modulus
    lmp = open_lammps()
    try:
        bound = setup(lmp, rest, law)
        for _ in range(30):
            dt = min(DT_SAFETY * bound, STRAIN_STEP_MAX / rate)
            lmp.commands_string(f"""
                timestep {dt!r}
                fix shear all deform 1 xy erate {rate!r} remap v flip yes
                fix move all spg/overdamped shear yes fphi {FPHI}
                run {int(np.ceil(0.05 / (rate * dt)))} post no
                unfix move
                unfix shear
                fix probe all spg/overdamped safety 1 fphi {FPHI}
                run 0 post no
                """)
            bound = lmp.extract_fix("probe", 0, 0)
            lmp.command("unfix probe")
        path = rest.with_name(rest.name.replace("rest", "flowing"))
        lmp.command(f"write_data {path}")
    finally:
        lmp.close()
    return path


def startup_curve(datafile, samples, law: str, modulus: float, integrator: str,
                  dt: float | None, safety: float = 1.0) -> tuple[np.ndarray, np.ndarray, float,
                                                                   float]:
    """sigma_xy against the strain of the forces' box over the first STRAIN at RATE_G; the
    time step (dt, or ``safety`` x the Euler stability bound when None) and that bound."""
    rate = RATE_G * modulus
    lmp = open_lammps()
    try:
        bound = setup(lmp, datafile, law)
        step = min(safety * bound if dt is None else dt, STRAIN_STEP_MAX / rate)
        steps = int(round(STRAIN / (rate * step)))
        every = max(2, steps // 100)
        lmp.commands_string(f"""
            timestep {step!r}
            fix shear all deform 1 xy erate {rate!r} remap v flip yes
            fix move all spg/overdamped shear yes fphi {FPHI} integrator {integrator}
            fix curve all ave/time {every} 1 {every} v_sxy file {samples}
            run {steps} post no
            """)
    finally:
        lmp.close()
    timestep, sxy = np.loadtxt(samples, unpack=True)
    steps_done = np.maximum(timestep - 0.5, 0)  # the midpoint of a sample's two parts
    return steps_done * step * rate, sxy, step, bound


@pytest.fixture(scope="module")
def reference(states):
    """Forward Euler at a quarter of the campaign's dt_safety, per (law, start)."""
    cache: dict[tuple[str, str], tuple] = {}

    def get(law: str, begin: str):
        if (law, begin) not in cache:
            modulus, paths = states(law)
            cache[law, begin] = startup_curve(paths[begin], paths[begin].with_suffix(".euler"),
                                              law, modulus, "euler", None, DT_SAFETY / 4)
        return cache[law, begin]

    return get


@pytest.mark.parametrize("divide", [1, 2])
@pytest.mark.parametrize("begin", ["rest", "flowing"])
@pytest.mark.parametrize("law", sorted(LAWS))
def test_implicit_startup_stress_follows_euler(states, reference, tmp_path, law, begin, divide):
    modulus, paths = states(law)
    strain_ref, sxy_ref, _, bound = reference(law, begin)
    strain, sxy, dt, _ = startup_curve(paths[begin], tmp_path / "implicit.txt", law, modulus,
                                       "implicit", DT_IMPLICIT / divide / modulus)
    if begin == "flowing" and divide == 1:
        assert dt >= 4 * bound, f"dt = {dt / bound:.2f} x forward Euler's stability bound"
    assert np.abs(sxy_ref).max() > 0.0
    window = (strain_ref >= strain[0]) & (strain_ref <= strain[-1])
    deviation = np.abs(np.interp(strain_ref[window], strain, sxy) - sxy_ref[window]).max()
    assert deviation <= 0.01 * np.abs(sxy_ref).max(), (
        f"G dt = {modulus * dt:.3g}: off by {deviation / np.abs(sxy_ref).max():.4f} of the largest "
        "stress")



RANKS_SCRIPT = """
units lj
atom_style sphere
boundary p p p
atom_modify map array
processors 1 * 1
pair_style spg {law}
read_data {datafile}
pair_coeff * *
neighbor 0.45 bin
neigh_modify delay 0 every 1 check yes
compute pv all pressure NULL virial
timestep {dt!r}
fix shear all deform 1 xy erate {rate!r} remap v flip yes
fix move all spg/overdamped shear yes fphi {fphi} integrator implicit
fix curve all print {every} "$(step) $(c_pv[4]:%.17g)" file curve.txt screen no
run {steps}
"""


@pytest.mark.parametrize("law", sorted(LAWS))
def test_implicit_startup_curve_agrees_on_one_and_two_ranks(states, tmp_path, law):
    """The flowing start-up curve at the campaign's implicit step on 1 and 2 ranks (split
    along y, so that the CG products need the ghosts of the other rank): equal to 1e-10 of
    its largest stress. Not bit for bit: the ranks sum forces and dot products in another
    order (measured 3e-14, n = 5, and 5e-14, piecewise)."""
    modulus, paths = states(law)
    rate = RATE_G * modulus
    dt = min(DT_IMPLICIT / modulus, STRAIN_STEP_MAX / rate)
    steps = int(round(STRAIN / (rate * dt)))
    curves = []
    for ranks in (1, 2):
        folder = tmp_path / f"ranks{ranks}"
        folder.mkdir()
        script = folder / "in.startup"
        script.write_text(RANKS_SCRIPT.format(law=LAWS[law], datafile=paths["flowing"], dt=dt,
                                              rate=rate, fphi=FPHI, every=max(2, steps // 100),
                                              steps=steps))
        run_lmp(script, ranks=ranks)
        curves.append(np.loadtxt(folder / "curve.txt", ndmin=2))
    serial, parallel = curves
    assert serial.shape[0] > 50
    np.testing.assert_array_equal(parallel[:, 0], serial[:, 0])
    difference = np.abs(parallel[:, 1] - serial[:, 1]).max()
    assert difference <= 1e-10 * np.abs(serial[:, 1]).max()


def adaptive_curve(datafile, samples, law: str, modulus: float,
                   tol: float) -> tuple[np.ndarray, np.ndarray, int]:
    """sigma_xy against the strain of each step's forces (the step's midpoint, f_ID[5]) over
    the first STRAIN at RATE_G with the adaptive step at ``tol``; the steps it took."""
    rate = RATE_G * modulus
    lmp = open_lammps()
    try:
        setup(lmp, datafile, law)
        lmp.commands_string(f"""
            timestep {DT_IMPLICIT / modulus!r}
            variable tilt_rate equal {rate!r}*ly
            variable dtilt equal v_tilt_rate*f_move[3]
            fix shear all deform 1 xy variable v_dtilt v_tilt_rate remap v flip yes
            fix move all spg/overdamped shear yes fphi {FPHI} integrator implicit &
                adapt {tol!r} dtmax {STRAIN_STEP_MAX / rate!r}
            variable t equal time
            fix curve all print 1 "$(f_move[5]:%.17g) $(v_sxy:%.17g)" file {samples} screen no
            fix stop all halt 1 v_t >= {STRAIN / rate * (1 - 1e-12)!r} error continue message no
            run 100000000 post no
            """)
        steps = int(lmp.extract_fix("move", 0, 1, 5))
    finally:
        lmp.close()
    time, sxy = np.loadtxt(samples, unpack=True)
    return time * rate, sxy, steps


@pytest.mark.parametrize("begin", ["rest", "flowing"])
@pytest.mark.parametrize("law", sorted(LAWS))
def test_adaptive_startup_stress_follows_euler(states, reference, tmp_path, law, begin):
    """The adaptive step at the campaign's tolerance (shear.adapt_tol) follows forward Euler's
    start-up curve (a quarter of dt_safety, as above) to 1% of its largest stress, from rest
    and from flow, in fewer steps than the fixed implicit step's 400."""
    modulus, paths = states(law)
    strain_ref, sxy_ref, _, _ = reference(law, begin)
    strain, sxy, steps = adaptive_curve(paths[begin], tmp_path / "adaptive.txt", law, modulus,
                                        SHEAR["adapt_tol"])
    window = (strain_ref >= strain[0]) & (strain_ref <= strain[-1])
    deviation = np.abs(np.interp(strain_ref[window], strain, sxy) - sxy_ref[window]).max()
    assert deviation <= 0.01 * np.abs(sxy_ref).max(), (
        f"off by {deviation / np.abs(sxy_ref).max():.4f} of the largest stress in {steps} steps")
    assert steps < 400
