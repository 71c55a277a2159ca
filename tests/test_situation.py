"""Situation assessment against hand-computed values."""

import numpy as np
import pytest

from hut_mj import situation
from hut_mj.situation import MapFrame, Units


def sam(x, y, rr=1000.0, rm=600.0, rk=300.0):
    return Units(np.array([[x, y]], float), np.array([rr]), np.array([rm]), np.array([rk]))


@pytest.mark.parametrize("distance, expected", [
    (1500.0, 0.0),                  # beyond radar range
    (1000.0, 0.0),                  # at the radar edge
    (800.0, 0.2 * 200 / 400),       # tracked: 0.2 (1000 - 800) / (1000 - 600)
    (600.0, 0.2),                   # kill-zone edge
    (450.0, 0.2 + 0.8 * 150 / 300),  # in the kill zone: 0.2 + 0.8 (600 - 450) / (600 - 300)
    (300.0, 1.0), (10.0, 1.0),      # no escape
])
def test_threat_level_of_one_sam(distance, expected):
    assert situation.threat_level(distance, 1000.0, 600.0, 300.0) == pytest.approx(expected)


def test_radar_station_threat_and_combination():
    radar = Units(np.array([[0.0, 0.0]]), np.array([800.0]), np.array([0.0]), np.array([0.0]))
    assert situation.combined_threat([400.0, 0.0], radar) == pytest.approx(0.1)  # 0.2 * 400/800
    both = Units(np.array([[0.0, 0.0], [0.0, 0.0]]), np.array([800.0, 1000.0]),
                 np.array([0.0, 600.0]), np.array([0.0, 300.0]))
    # Ts = 1 - (1 - 0.1)(1 - 0.6): the SAM at 400 m gives 0.2 + 0.8 * 200 / 300
    tp_sam = 0.2 + 0.8 * 200 / 300
    assert situation.combined_threat([400.0, 0.0], both) == pytest.approx(1 - 0.9 * (1 - tp_sam))


def test_zones():
    units = sam(0.0, 0.0)
    radar, kill = situation.in_zones(np.array([[900.0, 0], [500.0, 0], [1200.0, 0]]), units)
    assert radar.tolist() == [True, True, False]
    assert kill.tolist() == [False, True, False]


def test_map_red_channel_is_scaled_threat():
    units = sam(0.0, 0.0)
    frame = MapFrame((0.0, 0.0), 4200.0, 84)  # 50 m pixels
    image = situation.situation_map(units, frame, aircraft_xy=(1500.0, 1500.0),
                                    destination_xy=(-1500.0, -1500.0))
    assert image.shape == (84, 84, 3) and image.dtype == np.uint8
    centres = frame.pixel_centres()
    ts = situation.combined_threat(centres, units)
    np.testing.assert_array_equal(image[..., 0], np.rint(ts * 255).astype(np.uint8))
    assert image[41, 41, 0] == 255  # the SAM is at the centre
    row, col = frame.pixel_of((1500.0, 1500.0))
    assert image[row, col, 1] == 255 and row < 42 < col  # north-east of the centre
    row, col = frame.pixel_of((-1500.0, -1500.0))
    assert image[row, col, 2] == 255


def test_bad_units_are_rejected():
    with pytest.raises(ValueError, match="no_escape_radius <= kill_radius <= radar_range"):
        sam(0, 0, rr=500.0, rm=600.0)
    with pytest.raises(ValueError, match="finite radii"):
        sam(0, 0, rr=float("nan"))
