"""Layer compositing: "over" from bottom to top, straight alpha, only the drawn box visited."""

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.render._compositing import composite_layers, drawn_box


def test_composite_is_over_from_bottom_to_top():
    bottom = np.zeros((2, 2, 4), np.uint8)
    bottom[...] = (200, 0, 0, 255)
    top = np.zeros((2, 2, 4), np.uint8)
    top[0, 0] = (0, 0, 200, 128)
    out = composite_layers([bottom, None, top])
    assert tuple(out[1, 1]) == (200, 0, 0, 255)
    assert np.allclose(out[0, 0], (99, 0, 100, 255), atol=1)
    clear = composite_layers([np.zeros((2, 2, 4), np.uint8), top])
    assert tuple(clear[0, 0]) == (0, 0, 200, 128) and clear[1, 1, 3] == 0
    with pytest.raises(InputError):
        composite_layers([None])
    with pytest.raises(InputError, match="RGBA"):
        composite_layers([bottom, top[:1]])


def test_matches_the_formula_on_random_layers():
    rng = np.random.default_rng(3)
    layers = [rng.integers(0, 256, (40, 60, 4), dtype=np.uint8) for _ in range(3)]
    for layer in layers:
        layer[rng.random((40, 60)) < 0.4, 3] = 0
        layer[rng.random((40, 60)) < 0.3, 3] = 255  # opaque: hides what is below
    for layer in layers:
        layer[:5] = 0  # a transparent border outside the drawn box
    rgb = np.zeros((40, 60, 3))
    alpha = np.zeros((40, 60, 1))
    for layer in layers:
        a = layer[..., 3:] / 255.0
        rgb = rgb * (1 - a) + layer[..., :3] * a
        alpha = alpha * (1 - a) + a
    expected_rgb = np.where(alpha > 1e-6, rgb / np.maximum(alpha, 1e-6), 0)
    layers[0].setflags(write=False)  # frame buffers are frozen
    out = composite_layers(layers)
    assert np.abs(out[..., :3].astype(float) - expected_rgb).max() <= 1.0
    assert np.abs(out[..., 3] - alpha[..., 0] * 255).max() <= 0.5 + 1e-6
    assert composite_layers([np.zeros((8, 8, 4), np.uint8)]).max() == 0


def test_drawn_box():
    alpha = np.zeros((10, 20), np.uint8)
    assert drawn_box(alpha) is None
    alpha[3, 4] = alpha[6, 15] = 1
    assert drawn_box(alpha) == (slice(3, 7), slice(4, 16))
