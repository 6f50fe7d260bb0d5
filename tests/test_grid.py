"""GridSpec: the one metres <-> cells convention."""

import numpy as np
import pytest

from gridodom.errors import ValidationError
from gridodom.grid import GridSpec


def test_default_is_the_papers_grid():
    g = GridSpec()
    assert g.shape == (224, 224)
    assert g.resolution_m == pytest.approx(15 / 224)


def test_orientation_by_hand():
    g = GridSpec(size_cells=10, span_m=10.0)  # 1 m cells, covering [-5, 5)
    rows, cols = g.cell_index(np.array([[0.2, 0.3], [4.5, 0.0], [0.0, 4.5], [-4.9, -4.9]]))
    # +x is to the right (growing column), +y is up (shrinking row)
    assert cols.tolist() == [5, 9, 5, 0]
    assert rows.tolist() == [4, 5, 0, 9]  # y = 0 is the top edge of row 5


def test_round_trip_and_centre():
    g = GridSpec(size_cells=64, span_m=6.4)
    xy = np.random.default_rng(0).uniform(-3, 3, (50, 2))
    np.testing.assert_allclose(g.cells_to_metres(g.metres_to_cells(xy, (1, 2)), (1, 2)), xy)
    xs, ys = g.cell_centres()
    assert xs[0] == pytest.approx(-3.15) and ys[0] == pytest.approx(3.15)
    assert g.extent((1.0, 0.0)) == (-2.2, 4.2, -3.2, 3.2)


def test_invalid_specs():
    with pytest.raises(ValidationError, match="size_cells"):
        GridSpec(size_cells=1)
    with pytest.raises(ValidationError, match="span_m"):
        GridSpec(span_m=-1)
    with pytest.raises(ValidationError, match="robot_radius_m"):
        GridSpec(span_m=1.0, robot_radius_m=0.6)
