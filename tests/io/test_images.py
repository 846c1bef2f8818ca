"""PNG writing: lossless round trip of grey, RGB and RGBA, atomic, bad input refused."""

import imageio.v3 as iio
import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.io.images import encode_png, write_png


@pytest.mark.parametrize("shape", [(31, 17), (31, 17, 3), (31, 17, 4), (1, 5, 4), (6, 1)])
@pytest.mark.parametrize("level", [0, 1, 3])
def test_round_trip_is_lossless(tmp_path, shape, level):
    image = np.random.default_rng(level).integers(0, 256, shape, dtype=np.uint8)
    path = tmp_path / "frame.png"
    write_png(path, image, compress_level=level)
    back = iio.imread(path)
    np.testing.assert_array_equal(back, image)  # channel order kept (RGB, not BGR)
    assert not list(tmp_path.glob("*.tmp*"))


def test_transparent_frame_compresses_and_keeps_alpha(tmp_path):
    frame = np.zeros((512, 512, 4), np.uint8)
    frame[100:300, 200:260] = (200, 30, 10, 255)
    frame[150, 100:400, 3] = 128
    data = encode_png(frame)
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) < frame.nbytes / 50
    np.testing.assert_array_equal(iio.imread(data, extension=".png"), frame)
    # libpng (as Krita, Inkscape and OpenToonz read it) through OpenCV, which also checks CRCs
    import cv2

    back = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    np.testing.assert_array_equal(cv2.cvtColor(back, cv2.COLOR_BGRA2RGBA), frame)


def test_bad_input_names_the_file(tmp_path):
    path = tmp_path / "x.png"
    with pytest.raises(InputError, match="uint8") as info:
        write_png(path, np.zeros((4, 4), np.float32))
    assert "x.png" in str(info.value)
    with pytest.raises(InputError, match="uint8"):
        write_png(path, np.zeros((4, 4, 2), np.uint8))
    with pytest.raises(InputError, match="compression level"):
        write_png(path, np.zeros((4, 4), np.uint8), compress_level=4)
    assert not path.exists()
