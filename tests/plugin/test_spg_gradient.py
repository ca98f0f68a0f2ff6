"""The forces are minus the gradient of the total energy (central finite differences).

A random cluster of overlapping polydisperse spheres straddles the corner of a triclinic
periodic box, so the pairs are found through periodic images. Every Cartesian coordinate of
every sphere is displaced by +-h; the central difference of LAMMPS's total energy must equal
LAMMPS's force on that sphere to 1e-6 (relative to the sphere's force).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from spg_lammps import energy, evaluate, set_positions, start, state
from spg_reference import ALL_LAWS, EPS1, EPS2, Box, Law, polydisperse_radii, write_data

from analysis.lammps_plugin import open_lammps

#: Overlaps of the cluster stay in [EPS_MIN, EPS_MAX] and JOINT_GAP away from the joints,
#: so that the step never crosses a joint of the piecewise law (h / Rc << JOINT_GAP).
EPS_MIN, EPS_MAX, JOINT_GAP = 0.03, 0.45, 3e-3
STEP = 1e-6


def overlapping_cluster(n: int, seed: int) -> tuple[NDArray, NDArray]:
    """Grow a cluster: each new sphere overlaps a random earlier one.

    Every overlapping pair (not only the one grown from) has eps in [EPS_MIN, EPS_MAX] and
    keeps JOINT_GAP away from the piecewise joints; positions are centred on the origin.

    Returns
    -------
    tuple
        (positions (n, 3), radii (n,)).
    """
    rng = np.random.default_rng(seed)
    radii = polydisperse_radii(n, rng)
    x = np.zeros((n, 3))
    k = 1
    while k < n:
        parent = rng.integers(k)
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        rc = radii[parent] * radii[k] / (radii[parent] + radii[k])
        trial = x[parent] + (radii[parent] + radii[k] - rng.uniform(0.05, 0.4) * rc) * direction
        r = np.linalg.norm(x[:k] - trial, axis=1)
        rcs = radii[:k] * radii[k] / (radii[:k] + radii[k])
        eps = (radii[:k] + radii[k] - r) / rcs
        eps = eps[eps > 0.0]
        if (
            eps.min() >= EPS_MIN
            and eps.max() <= EPS_MAX
            and np.abs(eps - EPS1).min() > JOINT_GAP
            and np.abs(eps - EPS2).min() > JOINT_GAP
        ):
            x[k] = trial
            k += 1
    return x - x.mean(axis=0), radii


@pytest.fixture(scope="module")
def cluster_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Data file of a 16-sphere cluster wrapped around the corner of a tilted box."""
    x, radii = overlapping_cluster(16, seed=7)
    box = Box(np.zeros(3), np.array([30.0, 28.0, 26.0]), (6.0, -4.0, 3.0))
    frac = np.mod(x @ np.linalg.inv(box.h).T, 1.0)
    return write_data(tmp_path_factory.mktemp("cluster") / "cluster.data", box, frac @ box.h.T,
                      radii)


@pytest.mark.parametrize("law", ALL_LAWS, ids=lambda law: law.pair_style)
def test_forces_are_minus_energy_gradient(cluster_file: Path, law: Law) -> None:
    """-(U(x + h e) - U(x - h e)) / 2h equals the force component, for every coordinate."""
    lmp = open_lammps()
    try:
        start(lmp, cluster_file, law.pair_style)
        evaluate(lmp)
        s0 = state(lmp)
        fd = np.zeros_like(s0.x)
        for atom in range(len(s0.x)):
            for dim in range(3):
                values = []
                for sign in (1.0, -1.0):
                    x = s0.x.copy()
                    x[atom, dim] += sign * STEP
                    set_positions(lmp, x)
                    evaluate(lmp)
                    values.append(energy(lmp))
                fd[atom, dim] = -(values[0] - values[1]) / (2.0 * STEP)
    finally:
        lmp.close()
    norms = np.linalg.norm(s0.f, axis=1)
    assert norms.min() > 0.0
    err = np.linalg.norm(fd - s0.f, axis=1) / norms
    assert err.max() < 1e-6, err.max()
