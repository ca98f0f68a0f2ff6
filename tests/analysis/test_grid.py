"""The campaign's grid: spellings, runs, rates and paths (analysis/grid.py)."""

from __future__ import annotations

import pytest

from analysis import grid

CONFIG = {
    "laws": ["power1.5", "piecewise"],
    "phi": [0.80, 0.7],
    "seeds": [1, 2],
    "shear": {"rates": [1e-4, 0.01, 1e-3], "law_rates": {"piecewise": [0.01, 1e-3]},
              "rate_units": "G"},
    "nearfield": {"law": "power1.5", "ehd_phi": [0.8], "mu": [0.1, 1.0], "mu_phi": [0.7],
                  "lowest_rate": 1e-3},
}


def test_path_number_is_one_spelling():
    assert grid.path_number(0.80) == grid.path_number("0.8") == "0.8"
    assert grid.path_number(3e-7) == "3e-07"
    assert grid.mu_name(1.0) == "mu1" and grid.mu_name(0.10) == "mu0.1"


def test_flow_curves_and_their_rates():
    assert grid.flow_curves(CONFIG) == [
        ("power1.5", "none", "0.7"), ("power1.5", "none", "0.8"),
        ("piecewise", "none", "0.7"), ("piecewise", "none", "0.8"),
        ("power1.5", "ehd", "0.8"), ("power1.5", "mu0.1", "0.7"), ("power1.5", "mu1", "0.7"),
    ]
    assert grid.curve_rates(CONFIG, "power1.5") == ["0.01", "0.001", "0.0001"]
    assert grid.curve_rates(CONFIG, "piecewise") == ["0.01", "0.001"]
    assert grid.curve_rates(CONFIG, "power1.5", "ehd") == ["0.01", "0.001"]  # lowest_rate


def test_flow_runs_count_every_curve_rate_and_seed():
    runs = grid.flow_runs(CONFIG)
    # plain: 2 phi x (3 + 2) rates; near-field: 3 curves x 2 rates; all x 2 seeds
    assert len(runs) == (2 * 5 + 3 * 2) * 2
    assert len({tuple(r.values()) for r in runs}) == len(runs)
    assert runs[0] == {"law": "power1.5", "nearfield": "none", "phi": "0.7", "rate": "0.01",
                       "seed": "1"}


def test_paths_and_rates():
    assert grid.path(grid.PACKING, law="power5", seed=1, phi=0.70) == \
        "packings/law~power5/seed~1/phi~0.7/packing.data"
    assert grid.path(grid.run_dir("G"), law="power5", nearfield="none", phi=0.7, rate=1e-6,
                     seed=2) == "shear/law~power5/nearfield~none/phi~0.7/rate_G~1e-06/seed~2"
    assert grid.rate_estar(1e-4, 0.5, "G") == pytest.approx(5e-5)
    assert grid.rate_estar(1e-4, 0.5, "Estar") == 1e-4
    assert grid.rate_g(1e-4, 0.5, "Estar") == pytest.approx(2e-4)
    assert grid.rate_g(1e-4, 0.5, "G") == 1e-4
