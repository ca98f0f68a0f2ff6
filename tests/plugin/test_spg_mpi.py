"""One and two MPI ranks give the same sheared trajectory, to round-off.

The wheel's `lmp` runs the same input serially and under `mpirun -np 2` (and with newton off,
where pairs across ranks are computed on both sides). The run shears a jammed Hertz packing with
EHD and friction (ghost velocities across ranks and across the sheared
boundary) through two box flips; positions, velocities, forces, stress, contact statistics and
the stiffness bound of the time step at the end must agree.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from spg_lammps import BIN, run_lmp
from spg_reference import Box, minimum_image

SCRIPT = """
units lj
atom_style sphere
atom_modify map array
boundary p p p
newton {newton}
comm_modify vel yes
read_data {datafile}
change_box all triclinic
pair_style spg power 1.5 ehd yes mu 0.1
pair_coeff * *
neighbor 0.3 bin
neigh_modify delay 0 every 1 check yes
timestep 10.0
fix shear all deform 1 xy erate 1e-3 remap v
fix flow all spg/overdamped shear yes
compute press all pressure NULL virial
compute cp all pair spg
thermo_style custom step c_press[*] c_cp c_cp[1] c_cp[2]
thermo 50
run 200
print "$(c_press[1]:%.17g) $(c_press[2]:%.17g) $(c_press[3]:%.17g) $(c_press[4]:%.17g) &
$(c_press[5]:%.17g) $(c_press[6]:%.17g) $(c_cp:%.17g) $(c_cp[1]:%.17g) $(c_cp[2]:%.17g) &
$(f_flow:%.17g)" &
file stress.txt screen no
print "$(xlo:%.17g) $(ylo:%.17g) $(zlo:%.17g) $(lx:%.17g) $(ly:%.17g) $(lz:%.17g) &
$(xy:%.17g) $(xz:%.17g) $(yz:%.17g)" file box.txt screen no
write_dump all custom final.dump id x y z vx vy vz fx fy fz &
modify sort id format float %.17g
"""


def run(folder: Path, datafile: Path, ranks: int, newton: str) -> dict[str, NDArray]:
    """Run the script in ``folder``; the final stress, box and per-atom table."""
    folder.mkdir()
    script = folder / "in.shear"
    script.write_text(SCRIPT.format(newton=newton, datafile=datafile))
    run_lmp(script, ranks=ranks)
    box = np.loadtxt(folder / "box.txt")
    return {
        "stress": np.loadtxt(folder / "stress.txt"),
        "box": Box(box[:3], box[3:6], tuple(box[6:])),
        "atoms": np.loadtxt(folder / "final.dump", skiprows=9),
    }


@pytest.mark.slow
@pytest.mark.parametrize("newton", ["on", "off"])
def test_two_ranks_reproduce_one(packing, tmp_path: Path, newton: str) -> None:
    """Positions to 1e-9, forces, velocities and stresses to 1e-8 of their scale."""
    pack = packing(1000, seed=6)
    serial = run(tmp_path / "serial", pack.datafile, 1, "on")
    parallel = run(tmp_path / "parallel", pack.datafile, 2, newton)
    a, b = serial["atoms"], parallel["atoms"]
    np.testing.assert_array_equal(a[:, 0], np.arange(1, pack.n + 1))
    np.testing.assert_array_equal(b[:, 0], a[:, 0])
    assert serial["box"].tilts[0] == parallel["box"].tilts[0]
    assert abs(serial["box"].tilts[0]) < 0.5 * serial["box"].lengths[0]  # flipped twice
    d = minimum_image(a[:, 1:4] - b[:, 1:4], serial["box"])
    assert np.abs(d).max() < 1e-9
    for cols in (slice(4, 7), slice(7, 10)):
        scale = np.abs(a[:, cols]).max()
        np.testing.assert_allclose(b[:, cols], a[:, cols], rtol=0.0, atol=1e-8 * scale)
    sa, sb = serial["stress"], parallel["stress"]
    np.testing.assert_allclose(sb[:6], sa[:6], rtol=0.0, atol=1e-8 * np.abs(sa[:6]).max())
    assert sb[7] == sa[7]  # number of contacts
    np.testing.assert_allclose(sb[[6, 8]], sa[[6, 8]], rtol=1e-8)
    # the stiffness bound gathers per-atom sums over ranks (reverse communication)
    assert sb[9] == pytest.approx(sa[9], rel=1e-8)


RANK0_LAST = """
import sys, time
from analysis.jobs import Session
session = Session([])
session("units lj")
session("region r block 0 1 0 1 0 1")
session("create_box 1 r")
if session.rank == 0:
    time.sleep(3.0)  # rank 0's last writes (the HDF5 series, the checkpoint's removal)
    open(sys.argv[1], "w").write("written")
if sys.argv[2] == "barrier":
    session.barrier()
"""


@pytest.mark.parametrize("barrier", ["barrier", "none"])
def test_no_rank_leaves_before_rank_0_has_written(tmp_path: Path, barrier: str) -> None:
    """A rank that leaves a two-rank job ends it, rank 0 and its unwritten files with it, and
    the job still exits 0 (MPICH's mpirun): jobs.main ends with Session.barrier()."""
    script = tmp_path / "rank0_last.py"
    script.write_text(RANK0_LAST)
    out = tmp_path / "written.txt"
    done = subprocess.run([str(BIN / "mpirun"), "-np", "2", sys.executable, str(script),
                           str(out), barrier], cwd=Path(__file__).parents[2],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    # without the barrier the file is lost: the test shows that the barrier is what keeps it
    assert out.exists() == (barrier == "barrier")
