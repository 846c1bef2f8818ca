import io
import zipfile

import imageio.v3 as iio
import numpy as np
import pytest
from defusedxml import ElementTree

from sheetanim.errors import InputError
from sheetanim.io.openraster import write_openraster


def _layers(size=(40, 30)):
    w, h = size
    colour = np.zeros((h, w, 4), np.uint8)
    colour[5:25, 5:35] = (200, 60, 40, 255)
    lines = np.zeros((h, w, 4), np.uint8)
    lines[5, 5:35] = (10, 10, 10, 255)
    merged = colour.copy()
    merged[5, 5:35] = (10, 10, 10, 255)
    return [("lines", lines), ("colour", colour)], merged


def test_an_ora_unzips_to_its_stack_and_layers(tmp_path):
    layers, merged = _layers()
    path = tmp_path / "f.ora"
    write_openraster(path, layers, merged)
    with zipfile.ZipFile(path) as ora:
        infos = ora.infolist()
        # mimetype first, stored, so the type sits at byte 38 of the file.
        assert infos[0].filename == "mimetype" and infos[0].compress_type == zipfile.ZIP_STORED
        assert ora.read("mimetype") == b"image/openraster"
        assert path.read_bytes()[30:38] == b"mimetype"
        assert path.read_bytes()[38:54] == b"image/openraster"
        stack = ElementTree.fromstring(ora.read("stack.xml"))
        assert stack.tag == "image" and (stack.get("w"), stack.get("h")) == ("40", "30")
        found = [(e.get("name"), e.get("src")) for e in stack.find("stack")]
        assert found == [("lines", "data/lines.png"), ("colour", "data/colour.png")]
        for name, image in layers:
            assert np.array_equal(iio.imread(io.BytesIO(ora.read(f"data/{name}.png"))), image)
        assert np.array_equal(iio.imread(io.BytesIO(ora.read("mergedimage.png"))), merged)
        assert iio.imread(io.BytesIO(ora.read("Thumbnails/thumbnail.png"))).shape == (30, 40, 4)


def test_a_maintained_reader_opens_it(tmp_path):
    pyora = pytest.importorskip("pyora")
    layers, merged = _layers()
    path = tmp_path / "f.ora"
    write_openraster(path, layers, merged)
    project = pyora.Project.load(str(path))
    assert [layer.name for layer in project.children] == ["lines", "colour"]
    assert project.dimensions == (40, 30)
    rendered = np.asarray(project.get_image_data())
    assert np.array_equal(rendered[..., 3] > 0, merged[..., 3] > 0)


def test_big_frames_get_a_small_thumbnail_and_bad_layers_are_refused(tmp_path):
    layers, merged = _layers((600, 300))
    write_openraster(tmp_path / "big.ora", layers, merged)
    with zipfile.ZipFile(tmp_path / "big.ora") as ora:
        thumb = iio.imread(io.BytesIO(ora.read("Thumbnails/thumbnail.png")))
    assert thumb.shape == (128, 256, 4)
    for bad in ([("a", merged), ("a", merged)], [("../x", merged)], [("a", merged[:5])]):
        with pytest.raises(InputError):
            write_openraster(tmp_path / "bad.ora", bad, merged)
    assert not (tmp_path / "bad.ora").exists()
