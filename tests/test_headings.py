"""Heading proposals from wall directions (gridodom.headings): the turn between two scans of a room, without a
network or a search."""

import numpy as np
import pytest

from gridodom import se2
from gridodom.errors import ValidationError
from gridodom.headings import HEADING_BINS, direction_histograms, heading_proposals
from tests.synthetic import raycast, room_segments


def _pair(turn_deg, step=(0.6, 0.2), beams=360, fov_deg=360.0, seed=0):
    segs = room_segments(seed=seed)
    angles = np.radians(np.linspace(-fov_deg / 2, fov_deg / 2, beams, endpoint=fov_deg < 360))
    p1 = np.array([step[0], step[1], np.radians(turn_deg)])
    r0, r1 = raycast(np.zeros(3), angles, segs), raycast(p1, angles, segs)
    r0[~np.isfinite(r0)], r1[~np.isfinite(r1)] = np.nan, np.nan
    return r0[None], angles[None], r1[None], angles[None]


@pytest.mark.parametrize("turn_deg", [-70.0, -35.0, 0.0, 12.0, 48.0, 85.0])
def test_the_turn_is_among_the_best_proposals(turn_deg):
    """A room with turned boxes: the turn between two scans is one of the two best peaks (walls at right angles
    alias a quarter turn), and all proposals lie in [-90, 90) deg."""
    p = heading_proposals(*_pair(turn_deg), k=3)
    assert p.shape == (1, 3) and np.all(np.abs(np.degrees(p)) <= 90.0)
    off = np.abs(np.degrees(se2.wrap_angle(2 * (p[0, :2] - np.radians(turn_deg)))) / 2)  # modulo 180 deg
    assert off.min() < 3.0, (turn_deg, np.degrees(p))


def test_a_180_deg_scanner_proposes_the_turn_too():
    p = heading_proposals(*_pair(30.0, fov_deg=180.0, beams=181), k=2)
    off = np.abs(np.degrees(se2.wrap_angle(2 * (p[0] - np.radians(30.0)))) / 2)
    assert off.min() < 3.0


def test_scans_without_walls_propose_nothing_and_bad_shapes_are_named():
    r = np.full((2, 90), np.nan, np.float32)
    a = np.broadcast_to(np.linspace(-np.pi, np.pi, 90, endpoint=False), (2, 90)).astype(np.float32)
    r[1, :5] = 2.0  # a handful of points: fewer wall directions than a proposal needs
    assert np.all(np.isnan(heading_proposals(r, a, r, a, k=2)))
    assert direction_histograms(r, a).shape == (2, HEADING_BINS) and not direction_histograms(r, a).any()
    with pytest.raises(ValidationError, match="k must be >= 1"):
        heading_proposals(r, a, r, a, k=0)
    with pytest.raises(ValidationError, match=r"ranges and angles must be \(M, B\)"):
        direction_histograms(r[0], a[0])
    with pytest.raises(ValidationError, match="2 scans 1 but 1 scans 2"):
        heading_proposals(r, a, r[:1], a[:1], k=1)
