"""BVH reading and writing: real shared files round-trip, synthetic layouts, malformed input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.io.bvh import BvhData, format_bvh, parse_bvh, read_bvh, write_bvh
from sheetanim.motion._bvh_kinematics import rest_world_positions, world_positions
from tests.shared_files import shared_bvh_files

# A humanoid is assumed about 1.75 m tall, which turns the 1e-6 m round-trip tolerance into
# file units whatever the file's unit (CMU's odd unit, cm, dm).
_FIGURE_HEIGHT_M = 1.75


def _chain(root_channels: str = "Xposition Yposition Zposition Zrotation Xrotation Yrotation",
           child_channels: str = "Zrotation Xrotation Yrotation",
           frames: list[str] | None = None) -> str:
    frames = frames if frames is not None else [
        "1 2 3 10 20 30 40 50 60", "4 5 6 -10 -20 -30 -40 -50 -60"]
    root_count = len(root_channels.split())
    child_count = len(child_channels.split())
    return "\n".join([
        "HIERARCHY",
        "ROOT Hips",
        "{",
        "\tOFFSET 0 10 0",
        f"\tCHANNELS {root_count} {root_channels}",
        "\tJOINT Spine",
        "\t{",
        "\t\tOFFSET 0 5 0",
        f"\t\tCHANNELS {child_count} {child_channels}",
        "\t\tEnd Site",
        "\t\t{",
        "\t\t\tOFFSET 0 2 0",
        "\t\t}",
        "\t}",
        "}",
        "MOTION",
        f"Frames: {len(frames)}",
        "Frame Time: 0.04",
        *frames,
    ]) + "\n"


def _parse(text: str) -> BvhData:
    return parse_bvh(text.splitlines(keepends=True), path="test.bvh")


def test_synthetic_chain_fields() -> None:
    data = _parse(_chain())
    assert data.names == ("Hips", "Spine")
    assert data.parents.tolist() == [-1, 0]
    assert data.channels == (("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation",
                              "Yrotation"), ("Zrotation", "Xrotation", "Yrotation"))
    np.testing.assert_array_equal(data.offsets, [[0, 10, 0], [0, 5, 0]])
    assert np.isnan(data.end_sites[0]).all()
    np.testing.assert_array_equal(data.end_sites[1], [0, 2, 0])
    assert data.frames == 2 and data.frame_time == 0.04 and data.fps == pytest.approx(25.0)
    assert data.channel_starts.tolist() == [0, 6]
    assert data.channel_slices == (slice(0, 6), slice(6, 9))
    assert data.joint_index("Spine") == 1
    np.testing.assert_array_equal(data.motion[1], [4, 5, 6, -10, -20, -30, -40, -50, -60])
    with pytest.raises(InputError, match="no joint 'Head'"):
        data.joint_index("Head")


@pytest.mark.parametrize("order", ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"])
def test_every_channel_order_is_kept(order: str, tmp_path: Path) -> None:
    channels = " ".join(f"{axis}rotation" for axis in order)
    data = _parse(_chain(root_channels=f"Xposition Yposition Zposition {channels}",
                         child_channels=channels))
    assert data.channels[1] == tuple(f"{axis}rotation" for axis in order)
    write_bvh(tmp_path / "order.bvh", data)
    again = read_bvh(tmp_path / "order.bvh")
    assert again.channels == data.channels
    np.testing.assert_array_equal(again.motion, data.motion)


def test_six_channels_on_child_and_channel_subsets() -> None:
    six = "Zposition Xposition Yposition Xrotation Zrotation Yrotation"
    data = _parse(_chain(root_channels="Yposition Yrotation", child_channels=six,
                         frames=["1 2 3 4 5 6 7 8"]))
    assert data.channels == (("Yposition", "Yrotation"),
                             ("Zposition", "Xposition", "Yposition", "Xrotation", "Zrotation",
                              "Yrotation"))
    assert data.motion.shape == (1, 8)


def test_joint_without_channels_and_several_roots() -> None:
    text = "\n".join(["HIERARCHY", "ROOT A", "{", "OFFSET 0 0 0", "CHANNELS 1 Xrotation",
                      "JOINT B", "{", "OFFSET 1 0 0", "}", "}",
                      "ROOT C {", "OFFSET 0 1 0", "CHANNELS 0", "End Site {", "OFFSET 0 1 0", "}",
                      "}", "MOTION", "Frames: 2", "Frame Time: 1", "5", "6"])
    data = _parse(text)
    assert data.names == ("A", "B", "C")
    assert data.parents.tolist() == [-1, 0, -1]
    assert data.channels == (("Xrotation",), (), ())
    np.testing.assert_array_equal(data.motion, [[5], [6]])


def test_tabs_crlf_blank_lines_and_odd_spacing() -> None:
    text = _chain().replace("\n", "\r\n").replace("OFFSET 0 5 0", "OFFSET\t 0   5\t0  ")
    lines = text.split("\r\n")
    lines.insert(3, "   \t ")
    lines.insert(len(lines) - 2, "")  # a blank line between two frame lines
    text = "\r\n".join(lines)
    data = _parse(text)
    np.testing.assert_array_equal(data.offsets[1], [0, 5, 0])
    assert data.frames == 2
    np.testing.assert_array_equal(data.motion[1, :3], [4, 5, 6])


def test_keywords_case_insensitive_and_brace_on_joint_line() -> None:
    text = _chain().replace("ROOT Hips\n{", "root Hips {").replace("Frames:", "FRAMES:")
    data = _parse(text.replace("Zrotation Xrotation Yrotation", "ZROTATION xrotation Yrotation"))
    assert data.channels[1] == ("Zrotation", "Xrotation", "Yrotation")


def test_joint_name_with_spaces_round_trips() -> None:
    data = _parse(_chain().replace("JOINT Spine", "JOINT Left Up Leg"))
    assert data.names[1] == "Left Up Leg"
    assert parse_bvh(format_bvh(data)).names == data.names


def _malformed_cases() -> list[tuple[str, str, int, str]]:
    good = _chain()
    lines = good.splitlines()
    frame_start = lines.index("Frame Time: 0.04") + 2  # 1-based line of the first frame
    without_brace = "\n".join(lines[:13] + lines[14:])  # drop the closing brace of Spine
    return [
        ("empty", "", 1, "empty file"),
        ("no hierarchy", "HELLO\n", 1, "HIERARCHY"),
        ("missing brace", without_brace, 15, "expected OFFSET, CHANNELS, JOINT"),
        ("missing open brace", good.replace("\t{\n\t\tOFFSET 0 5", "\t\tOFFSET 0 5"), 7, "'{'"),
        ("unknown channel", good.replace("Zrotation Xrotation Yrotation", "Zrotation Xrot Y"),
         5, "unknown channel 'Xrot'"),
        ("channel count", good.replace("CHANNELS 3", "CHANNELS 4"), 9, "declares 4"),
        ("duplicate channel", good.replace("Zrotation Xrotation Yrotation",
                                           "Zrotation Zrotation Yrotation"), 5, "twice"),
        ("offset values", good.replace("OFFSET 0 5 0", "OFFSET 0 5"), 8, "expected 3 numbers"),
        ("offset text", good.replace("OFFSET 0 5 0", "OFFSET 0 five 0"), 8, "'0 five 0'"),
        ("offset nan", good.replace("OFFSET 0 5 0", "OFFSET 0 nan 0"), 8, "finite"),
        ("missing offset", good.replace("\t\tOFFSET 0 5 0\n", ""), 13, "without an OFFSET"),
        ("duplicate name", good.replace("JOINT Spine", "JOINT Hips"), 6, "already used"),
        ("missing motion", good.split("MOTION")[0], 15, "unexpected end of file"),
        ("missing frames", good.replace("Frames: 2\n", ""), 17, "Frames:"),
        ("bad frame count", good.replace("Frames: 2", "Frames: two"), 17, "whole number"),
        ("bad frame time", good.replace("Frame Time: 0.04", "Frame Time: -1"), 18, "between"),
        # Reproducers from fuzzing: '²' passes str.isdigit() but not int(); 1e-320 s overflows
        # 1 / frame time; zero frames left later steps nothing to index.
        ("superscript frames", good.replace("Frames: 2", "Frames: \u00b2"), 17, "whole number"),
        ("superscript channels", good.replace("CHANNELS 3", "CHANNELS \u00b3"), 9,
         "CHANNELS <count>"),
        ("long name", good.replace("JOINT Spine", "JOINT " + "S" * 10_000), 6, "at most 200"),
        ("zero frames", good.replace("Frames: 2", "Frames: 0"), 17, "at least 1"),
        ("tiny frame time", good.replace("Frame Time: 0.04", "Frame Time: 1e-320"), 18,
         "between 0.0001 and 60"),
        ("huge frame time", good.replace("Frame Time: 0.04", "Frame Time: 1e308"), 18,
         "between"),
        ("too few values", good.replace("4 5 6 -10 -20 -30 -40 -50 -60", "4 5 6 -10"),
         frame_start + 1, "expected 9 values"),
        ("too many values", good.replace("1 2 3 10", "1 2 3 10 11"), frame_start, "found 10"),
        ("non-numeric", good.replace("4 5 6 -10", "4 5 x -10"), frame_start + 1,
         "value 3 is 'x'"),
        ("nan value", good.replace("4 5 6 -10", "4 5 NaN -10"), frame_start + 1, "finite"),
        ("inf value", good.replace("1 2 3 10", "1 2 inf 10"), frame_start, "finite"),
        ("fewer frames", good.replace("Frames: 2", "Frames: 3"), frame_start + 1,
         "ends after 2 frame lines"),
        ("more frames", good.replace("Frames: 2", "Frames: 1"), frame_start + 1,
         "more frame lines"),
        ("garbage", "HIERARCHY\nROOT A\n{\n\x00\x01\ufffd\ufffd\n", 4, "expected OFFSET"),
        ("no channels", "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 0\n"
         "Frame Time: 1\n", 6, "no channels"),
    ]


@pytest.mark.parametrize("name,text,line,message", _malformed_cases(),
                         ids=[case[0] for case in _malformed_cases()])
def test_malformed_input_names_line(name: str, text: str, line: int, message: str) -> None:
    with pytest.raises(InputError, match=message) as caught:
        _parse(text)
    assert caught.value.line == line, str(caught.value)
    assert caught.value.path == "test.bvh"
    assert "test.bvh, line" in str(caught.value)


def test_errors_after_the_first_chunk_name_the_right_line() -> None:
    # 20000 frame lines spans several parse chunks; blank lines must not shift the count.
    header = ["HIERARCHY", "ROOT A", "{", "OFFSET 0 0 0", "CHANNELS 1 Xrotation", "}",
              "MOTION", "Frames: 20000", "Frame Time: 0.01"]
    frames = [f"{i}" for i in range(20000)]
    frames.insert(5000, "")
    frames[15000] = "1 2"
    with pytest.raises(InputError) as caught:
        parse_bvh(header + frames)
    assert caught.value.line == len(header) + 15001
    frames[15000] = "14999"
    data = parse_bvh(header + frames)
    np.testing.assert_array_equal(data.motion[:, 0], np.arange(20000))


@pytest.mark.parametrize("where", ["OFFSET 0 5 0", "1 2 3 10"])
def test_implausible_values_are_refused(where: str) -> None:
    text = _chain().replace(where, where.replace("5", "1e308").replace("2", "1e308"))
    with pytest.raises(InputError, match="at most 1e"):
        _parse(text)


def test_a_byte_order_mark_is_read(tmp_path: Path) -> None:
    path = tmp_path / "bom.bvh"
    path.write_bytes(b"\xef\xbb\xbf" + _chain().encode())
    assert read_bvh(path).frames == 2


def test_read_binary_garbage_and_missing_file(tmp_path: Path) -> None:
    garbage = tmp_path / "garbage.bvh"
    garbage.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(InputError) as caught:
        read_bvh(garbage)
    assert caught.value.line == 1 and caught.value.path == str(garbage)
    with pytest.raises(InputError, match="cannot read"):
        read_bvh(tmp_path / "absent.bvh")


def test_write_is_atomic_and_creates_missing_folders(tmp_path: Path) -> None:
    data = _parse(_chain())
    target = tmp_path / "out.bvh"
    target.write_text("old")
    write_bvh(target, data)
    assert [p.name for p in tmp_path.iterdir()] == ["out.bvh"]
    assert target.read_text().startswith("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 10 0\n")
    write_bvh(tmp_path / "absent" / "out.bvh", data)
    assert (tmp_path / "absent" / "out.bvh").read_text() == target.read_text()
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="cannot write"):
        write_bvh(tmp_path / "file" / "out.bvh", data)  # a file where a folder should be


def test_written_layout_is_standard() -> None:
    lines = list(format_bvh(_parse(_chain())))
    assert all(line.endswith("\n") and line.count("\n") == 1 for line in lines)
    stripped = [line.strip() for line in lines]
    assert stripped[:5] == ["HIERARCHY", "ROOT Hips", "{", "OFFSET 0 10 0",
                            "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
                            "Yrotation"]
    assert stripped[6:12] == ["{", "OFFSET 0 5 0", "CHANNELS 3 Zrotation Xrotation Yrotation",
                              "End Site", "{", "OFFSET 0 2 0"]
    assert stripped[14:18] == ["}", "MOTION", "Frames: 2", "Frame Time: 0.04"]


def test_writer_reorders_non_depth_first_joints() -> None:
    # Joints listed breadth first: the file must be depth first, columns moving with joints.
    data = BvhData(names=("root", "a", "b", "a_child"), parents=np.array([-1, 0, 0, 1]),
                   offsets=np.array([[0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 1, 0]], float),
                   channels=(("Zrotation",), ("Zrotation",), ("Zrotation",), ("Zrotation",)),
                   end_sites=np.full((4, 3), np.nan), frame_time=0.1,
                   motion=np.array([[10.0, 20.0, 30.0, 40.0]]))
    again = parse_bvh(format_bvh(data))
    assert again.names == ("root", "a", "a_child", "b")
    np.testing.assert_array_equal(again.motion, [[10, 20, 40, 30]])
    order = [data.joint_index(name) for name in again.names]
    np.testing.assert_allclose(world_positions(again), world_positions(data)[:, order])


def test_bvhdata_validates_arguments() -> None:
    data = _parse(_chain())
    fields = dict(names=data.names, parents=data.parents, offsets=data.offsets,
                  channels=data.channels, end_sites=data.end_sites, frame_time=0.04,
                  motion=data.motion)
    for change, argument in ((dict(parents=np.array([1, -1])), "parents"),
                             (dict(offsets=np.zeros((3, 3))), "offsets"),
                             (dict(channels=(("Xrotation",), ("Wrotation",))), "channels"),
                             (dict(motion=np.zeros((2, 5))), "motion"),
                             (dict(motion=np.full((2, 9), np.nan)), "motion"),
                             (dict(frame_time=0.0), "frame_time"),
                             (dict(names=("A", "A")), "names")):
        with pytest.raises(InputError) as caught:
            BvhData(**{**fields, **change})
        assert caught.value.argument == argument
    assert data.with_motion(data.motion[:1], frame_time=0.5).frames == 1


@pytest.mark.parametrize("path", shared_bvh_files(), ids=lambda p: p.name)
def test_shared_file_round_trip(path: Path, tmp_path: Path) -> None:
    data = read_bvh(path)
    assert data.frames > 0 and len(data) > 0 and data.path == str(path)
    write_bvh(tmp_path / path.name, data)
    again = read_bvh(tmp_path / path.name)
    assert again.names == data.names and again.channels == data.channels
    np.testing.assert_array_equal(again.parents, data.parents)
    np.testing.assert_array_equal(np.isnan(again.end_sites), np.isnan(data.end_sites))
    assert again.frame_time == pytest.approx(data.frame_time, rel=1e-9)
    rest = rest_world_positions(data, end_sites=True)
    units_per_metre = np.ptp(rest, axis=0).max() / _FIGURE_HEIGHT_M
    before = world_positions(data, end_sites=True)
    after = world_positions(again, end_sites=True)
    assert np.abs(after - before).max() < 1e-6 * units_per_metre


def test_channels_line_always_follows_offset() -> None:
    # Blender's importer reads the line after OFFSET as CHANNELS, so joints without channels
    # must still get a 'CHANNELS 0' line.
    text = "\n".join(["HIERARCHY", "ROOT A", "{", "OFFSET 0 0 0", "CHANNELS 1 Xrotation",
                      "JOINT B", "{", "OFFSET 1 0 0", "}", "}", "MOTION", "Frames: 1",
                      "Frame Time: 1", "5"])
    lines = [line.strip() for line in format_bvh(_parse(text))]
    for index, line in enumerate(lines):
        if line.startswith(("ROOT", "JOINT")):
            assert lines[index + 1] == "{" and lines[index + 2].startswith("OFFSET")
            assert lines[index + 3].startswith("CHANNELS")
    assert "CHANNELS 0" in lines
