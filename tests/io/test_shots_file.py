from pathlib import Path

import pytest

from sheetanim.errors import InputError
from sheetanim.io.shots_file import Shot, check_unique_shots, read_shots_file

SHOT = '''
[[shot]]
project = "hero.sheetanim"
motion = "walk"
out = "out/a"
'''


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "hero.sheetanim").mkdir()
    (tmp_path / "motions").mkdir()
    (tmp_path / "motions" / "run.bvh").write_text("HIERARCHY\n")
    return tmp_path


def _write(folder: Path, text: str) -> Path:
    path = folder / "SHOTS.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_shots_are_read_in_order_with_paths_from_the_files_folder(folder):
    path = _write(folder, SHOT + '''
[[shot]]
name = "run side"
project = "hero.sheetanim"
motion = "motions/run.bvh"
frames = "2:-1"
camera = "orbit:0:90@10"
style = "sketchy"
formats = "png, MP4,gif"
out = "out/b"
fps = 24
size = 96
framing = "follow"
on_twos = true
layers = true
''')
    first, second = read_shots_file(path)
    assert first == Shot("shot 1", folder / "hero.sheetanim", "walk", folder / "out/a",
                         index=1, source=path)
    assert (first.frames, first.camera, first.style, first.formats, first.fps,
            first.size) == (None, "front", None, ("png",), None, 512)
    assert second.name == "run side" and second.index == 2
    assert second.motion == folder / "motions" / "run.bvh"
    assert second.formats == ("png", "mp4", "gif") and second.fps == 24.0
    assert (second.frames, second.camera, second.style, second.size, second.framing,
            second.on_twos, second.layers) == ("2:-1", "orbit:0:90@10", "sketchy", 96,
                                               "follow", True, True)


def test_absolute_paths_are_kept(folder, tmp_path_factory):
    out = tmp_path_factory.mktemp("elsewhere") / "shot"
    path = _write(folder, SHOT.replace('"out/a"', f'"{out}"'))
    assert read_shots_file(path)[0].out == out


@pytest.mark.parametrize(("line", "key", "expected"), [
    ('motion = "wlak"', "motion", "expected a BVH file or a built-in motion"),
    ('motion = "motions/missing.bvh"', "motion", "expected a BVH file"),
    ('project = "missing.sheetanim"', "project", "expected a project folder"),
    ('frames = "one:two"', "frames", "expected START:END"),
    ('formats = ["png", "avi"]', "formats", "expected formats among"),
    ("formats = 3", "formats", "expected a list of formats"),
    ("size = 8", "size", "expected a whole number of pixels"),
    ("size = 96.5", "size", "expected a whole number of pixels"),
    ("fps = -24", "fps", "expected a positive frame rate"),
    ("fps = true", "fps", "expected a positive frame rate"),
    ('framing = "tight"', "framing", "expected shot or follow"),
    ('on_twos = "yes"', "on_twos", "expected true or false"),
    ("camera = 90", "camera", "expected a non-empty string"),
    ('zoom = 2', "zoom", "unknown key"),
    ('name = ""', "name", "expected a non-empty string"),
])
def test_a_bad_value_names_the_file_the_shot_and_the_key(folder, line, key, expected):
    second = SHOT.replace('"out/a"', '"out/b"')
    # The line replaces the shot's own key where it has one, else it is added.
    own = line.split(" = ")[0] + " = "
    lines = [text for text in second.splitlines() if not text.startswith(own)]
    path = _write(folder, SHOT + "\n".join(lines) + "\n" + line + "\n")
    with pytest.raises(InputError) as caught:
        read_shots_file(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: shot 2 (") and f") {key}: " in message
    assert expected in message


def test_a_missing_key_names_the_shot(folder):
    path = _write(folder, '[[shot]]\nname = "a"\nproject = "hero.sheetanim"\nout = "x"\n')
    with pytest.raises(InputError, match=r"shot 1 \('a'\) motion: missing"):
        read_shots_file(path)


@pytest.mark.parametrize(("text", "expected"), [
    ("", "expected at least one"),
    ("shot = 3\n", "expected at least one"),
    ('title = "x"\n' + SHOT, "expected only"),
    ("[[shot]\n", "not valid TOML"),
])
def test_a_file_without_shots_is_refused(folder, text, expected):
    with pytest.raises(InputError, match=expected) as caught:
        read_shots_file(_write(folder, text))
    assert caught.value.path == str(folder / "SHOTS.toml")


def test_toml_errors_name_the_line(folder):
    with pytest.raises(InputError) as caught:
        read_shots_file(_write(folder, SHOT + "size = = 3\n"))
    assert caught.value.line == 6


def test_not_utf8_and_missing_files_are_input_errors(folder):
    path = folder / "SHOTS.toml"
    path.write_bytes(b"[[shot]]\nname = \"\xff\"\n")
    with pytest.raises(InputError, match="UTF-8"):
        read_shots_file(path)
    with pytest.raises(InputError, match="cannot read"):
        read_shots_file(folder / "none.toml")


def test_two_shots_may_not_share_a_name_or_a_folder(folder):
    twice = SHOT + SHOT.replace("[[shot]]", '[[shot]]\nname = "shot 1"').replace(
        '"out/a"', '"out/b"')
    with pytest.raises(InputError, match=r"shot 2 \('shot 1'\) name: .*shot 1 has it"):
        read_shots_file(_write(folder, twice))
    with pytest.raises(InputError, match=r"shot 2 \('shot 2'\) out: .*shot 1 writes"):
        read_shots_file(_write(folder, SHOT + SHOT.replace('"out/a"', '"out/./a"')))


def test_shots_made_in_python_take_text_paths(folder):
    a = Shot("a", str(folder / "hero.sheetanim"), "walk", "out/a", formats=["png"])
    assert a.project == folder / "hero.sheetanim" and a.out == Path("out/a")
    assert a.formats == ("png",)
    with pytest.raises(InputError, match=r"shot 2 \('b'\) out: .*shot 1 writes"):
        check_unique_shots([a, Shot("b", a.project, "run", "out/a", index=2)])
