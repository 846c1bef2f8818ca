import time
import zlib

import cv2
import numpy as np
import pytest
from PIL import Image

from sheetanim.errors import InputError
from sheetanim.io.sheet_image import MAX_SIDE_PX, read_sheet_image


def _picture(h=40, w=60):
    y, x = np.mgrid[0:h, 0:w]
    return np.stack([x * 4, y * 6, (x + y) * 2], axis=-1).astype(np.uint8)


def test_rgb_rgba_grey_palette_and_jpeg_become_rgba(tmp_path):
    rgb = _picture()
    Image.fromarray(rgb).save(tmp_path / "rgb.png")
    out = read_sheet_image(tmp_path / "rgb.png")
    assert out.shape == (40, 60, 4) and out.dtype == np.uint8
    assert np.array_equal(out[..., :3], rgb) and np.all(out[..., 3] == 255)

    rgba = np.dstack([rgb, np.arange(60, dtype=np.uint8)[None, :].repeat(40, 0) * 4])
    Image.fromarray(rgba).save(tmp_path / "rgba.png")
    assert np.array_equal(read_sheet_image(tmp_path / "rgba.png"), rgba)

    Image.fromarray(rgb[..., 0]).save(tmp_path / "grey.png")
    grey = read_sheet_image(tmp_path / "grey.png")
    assert np.array_equal(grey[..., 1], rgb[..., 0]) and np.all(grey[..., 3] == 255)

    palette = Image.fromarray(rgb).quantize(16)
    palette.info["transparency"] = 0
    palette.save(tmp_path / "palette.png", transparency=0)
    pal = read_sheet_image(tmp_path / "palette.png")
    assert pal.shape == (40, 60, 4) and 0 < (pal[..., 3] == 0).sum() < pal[..., 3].size

    Image.fromarray(rgb).save(tmp_path / "photo.jpg", quality=95)
    jpeg = read_sheet_image(tmp_path / "photo.jpg")
    assert np.abs(jpeg[..., :3].astype(int) - rgb).mean() < 4


def test_16_bit_files_are_scaled_not_clipped(tmp_path):
    grey16 = (np.linspace(0, 65535, 60)[None, :].repeat(40, 0)).astype(np.uint16)
    cv2.imwrite(str(tmp_path / "grey16.png"), grey16)
    out = read_sheet_image(tmp_path / "grey16.png")
    assert np.abs(out[0, :, 0].astype(int) - np.linspace(0, 255, 60)).max() <= 1
    rgb16 = (_picture().astype(np.uint16) * 257)
    cv2.imwrite(str(tmp_path / "rgb16.png"), rgb16[..., ::-1])
    out = read_sheet_image(tmp_path / "rgb16.png")
    assert np.abs(out[..., :3].astype(int) - _picture()).max() <= 1


def test_exif_orientation_is_applied(tmp_path):
    rgb = _picture()
    exif = Image.Exif()
    exif[0x0112] = 6  # rotate 90 degrees clockwise to display
    Image.fromarray(rgb).save(tmp_path / "rotated.jpg", exif=exif, quality=95)
    out = read_sheet_image(tmp_path / "rotated.jpg")
    assert out.shape == (60, 40, 4)
    assert np.abs(out[..., :3].astype(int) - np.rot90(rgb, -1)).mean() < 4


def _png_header_only(path, width, height):
    """A PNG whose header claims width x height but holds one tiny data chunk."""
    def chunk(kind, data):
        return (len(data).to_bytes(4, "big") + kind + data
                + zlib.crc32(kind + data).to_bytes(4, "big"))
    ihdr = width.to_bytes(4, "big") + height.to_bytes(4, "big") + bytes([8, 2, 0, 0, 0])
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
                     + chunk(b"IDAT", zlib.compress(b"\0" * 16)) + chunk(b"IEND", b""))


def test_oversized_images_are_refused_from_the_header(tmp_path):
    wide = tmp_path / "wide.png"
    Image.fromarray(np.full((10, 20000, 3), 255, np.uint8)).save(wide)
    with pytest.raises(InputError) as err:
        read_sheet_image(wide)
    message = str(err.value)
    assert str(wide) in message and "20000x10" in message and str(MAX_SIDE_PX) in message
    huge = tmp_path / "huge.png"
    _png_header_only(huge, 20000, 20000)  # 1.2 GB of pixels were it decoded
    start = time.perf_counter()
    with pytest.raises(InputError, match=str(MAX_SIDE_PX)) as err:
        read_sheet_image(huge)
    assert str(huge) in str(err.value) and time.perf_counter() - start < 1.0


def test_largest_accepted_side(tmp_path):
    path = tmp_path / "tall.png"
    Image.fromarray(np.full((MAX_SIDE_PX, 4), 200, np.uint8)).save(path)
    assert read_sheet_image(path).shape == (MAX_SIDE_PX, 4, 4)


def test_missing_corrupt_truncated_and_other_files_are_refused(tmp_path):
    with pytest.raises(InputError, match="no such file") as err:
        read_sheet_image(tmp_path / "absent.png")
    assert "absent.png" in str(err.value)
    with pytest.raises(InputError, match="a folder"):
        read_sheet_image(tmp_path)
    garbage = tmp_path / "garbage.png"
    garbage.write_bytes(b"this is not an image at all" * 10)
    with pytest.raises(InputError, match="PNG or JPEG") as err:
        read_sheet_image(garbage)
    assert str(garbage) in str(err.value)
    for name in ("cut.png", "cut.jpg"):
        whole = tmp_path / f"whole{name[-4:]}"
        Image.fromarray(_picture(200, 300)).save(whole)
        cut = tmp_path / name
        cut.write_bytes(whole.read_bytes()[: whole.stat().st_size // 2])
        with pytest.raises(InputError, match="corrupt or truncated") as err:
            read_sheet_image(cut)
        assert str(cut) in str(err.value)
    gif = tmp_path / "anim.gif"
    Image.fromarray(_picture()).save(gif)
    with pytest.raises(InputError, match="found a GIF image"):
        read_sheet_image(gif)
