"""``optimize_cant`` against the paper's grid and a fine local grid of the same objective."""

import batch_helpers
import jax.numpy as jnp
import numpy as np
import pytest

from rocketjax import optimize
from rocketjax.montecarlo.statistics import confidence_ellipse
from rocketjax.studies.paper import published as paper_results
from rocketjax.studies.paper import rocket as paper

pytestmark = pytest.mark.slow
DRAWS = 16
LIMITS = (26.0, 26.0)


def _grid_objective(mission, cells_deg):
    """Area (km²) and mean max spins of the optimiser's own objective on many cells at once."""
    distribution = optimize.smooth_uncertainty().sources[0].distribution
    phi, theta = batch_helpers.misalignment_angles(0, DRAWS, distribution)
    out = batch_helpers.run_cants(
        mission, jnp.radians(jnp.asarray(cells_deg)), phi, theta, optimize.default_options(DRAWS)
    )
    area = np.array(
        [
            float(confidence_ellipse(out.release_position[c, :, :2]).area) / 1e6
            for c in range(len(cells_deg))
        ]
    )
    return area, np.asarray(out.max_spin.mean(axis=1))


def test_optimiser_beats_the_paper_grid_and_its_neighbourhood():
    mission = paper.paper_mission()
    result = optimize.optimize_cant(
        mission, num_draws=DRAWS, iterations=20, learning_rate=0.02, log=lambda *a: None
    )
    spins = result["max_spin_rad_s"]
    assert spins["burn1"] <= LIMITS[0] and spins["burn2"] <= LIMITS[1]
    grid = paper_results.CANT_GRID_DEG
    cells = [[a, b] for a in grid for b in grid]
    area, spin = _grid_objective(mission, cells)
    feasible = np.all(spin <= np.asarray(LIMITS), axis=1)
    best_cell = area[feasible].min()
    best_at = np.asarray(cells)[feasible][area[feasible].argmin()]
    print(
        "optimum",
        result["cant1_deg"],
        result["cant2_deg"],
        result["area_km2"],
        "best feasible grid cell",
        best_at,
        best_cell,
    )
    # the same objective at the grid cells: the optimum may not be worse (1e-6: float noise)
    assert result["area_km2"] <= best_cell * (1 + 1e-6)
    offsets = np.arange(-2, 3) * 0.01
    local = [[result["cant1_deg"] + a, result["cant2_deg"] + b] for a in offsets for b in offsets]
    local = np.clip(local, 0.0, None)
    local_area, local_spin = _grid_objective(mission, local.tolist())
    local_feasible = np.all(local_spin <= np.asarray(LIMITS), axis=1)
    print("fine local grid best", local_area[local_feasible].min())
    assert result["area_km2"] <= local_area[local_feasible].min() * 1.01
