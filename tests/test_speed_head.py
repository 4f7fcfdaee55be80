import numpy as np
import pytest
import torch

from semloco.perception.speed_head import SpeedHead, region_speed, trapezoid_mask


def test_trapezoid_is_the_bottom_quarter_narrowing_upwards():
    m = trapezoid_mask(240, 424)
    rows = np.flatnonzero(m.any(axis=1))
    assert rows.min() == 180 and rows.max() == 239  # bottom quarter
    bottom, top = m[239].sum(), m[180].sum()
    assert bottom == pytest.approx(0.5 * 240, abs=2) and top == pytest.approx(0.2 * 240, abs=2)
    cols = np.flatnonzero(m[239])
    assert (cols.min() + cols.max()) / 2 == pytest.approx(424 / 2, abs=1)  # centred


def test_region_speed_averages_only_the_region():
    mask = torch.from_numpy(trapezoid_mask(60, 106))
    speed_map = torch.zeros(2, 60, 106)
    speed_map[:, mask] = 1.25
    speed_map[1, ~mask] = 9.0  # outside the region: ignored
    np.testing.assert_allclose(region_speed(speed_map, mask).numpy(), [1.25, 1.25])
    with pytest.raises(ValueError, match="region mask"):
        region_speed(speed_map, torch.zeros(60, 106, dtype=torch.bool))


def test_speed_head_is_per_pixel():
    head = SpeedHead()
    emb = torch.randn(1, 48, 6, 8)
    out = head(emb)
    assert out.shape == (1, 6, 8)
    # a pixel's speed depends on that pixel's embedding only
    emb2 = emb.clone()
    emb2[:, :, 0, 0] += 1.0
    diff = (head(emb2) - out).abs()[0]
    assert diff[0, 0] > 0 and diff.flatten()[1:].max() == 0
