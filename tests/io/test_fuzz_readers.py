"""Property tests of the file readers: any mutation of a valid file loads or is an InputError.

Each reader gets small valid documents changed by hypothesis (bytes replaced, inserted or cut,
numbers swapped for hostile ones, deep nesting, other encodings); reading must either succeed
or raise sheetanim's InputError, with a message free of numpy reprs, within the deadline.
``benchmarks/fuzz_readers.py`` does the same at scale on the real files.
"""

import json
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from sheetanim.errors import InputError
from sheetanim.io.bvh import read_bvh
from sheetanim.io.joint_mapping import read_joint_mapping
from sheetanim.io.joints_file import ANIMATED_DRAWINGS_JOINTS, read_joints_file
from sheetanim.io.strokes_json import read_strokes_json
from sheetanim.io.strokes_svg import read_strokes_svg

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FUZZ = settings(max_examples=50, deadline=2000, database=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])

BVH = b"""HIERARCHY
ROOT Hips
{
  OFFSET 0.0 0.0 0.0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0.0 10.5 0.0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0.0 12.0 0.0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0333333
0.0 90.0 0.0 0.0 0.0 0.0 1.5 -2.0 3.0
0.1 90.1 0.0 1.0 0.5 0.0 1.0 -1.0 2.0
0.2 90.2 0.1 2.0 1.0 0.0 0.5 0.0 1.0
"""
STROKES = json.dumps([{"points": [[10.5, 20.0], [30.25, 40.0], [50.0, 45.5]],
                       "pressure": [0.5, 1.0, 0.75], "width": 2.5,
                       "colour": [0.1, 0.1, 0.1, 1.0]},
                      {"points": [[1, 2], [3, 4]]}], indent=1).encode()
SVG = b"""<?xml version="1.0"?>
<svg xmlns="http://www.w3.org/2000/svg" width="400" height="300" viewBox="0 0 400 300">
  <g transform="translate(10,20) scale(1.5)" stroke="#202020" fill="none" stroke-width="2">
    <path d="M 10 10 L 90 40 C 40,10 65,10 95,80 S 150,150 180,80 Q 200 40 220 80 T 260 80"/>
    <path d="m 20 150 a 25 25 0 1 0 50 0 z"/>
    <polyline points="1,1 20,30 40,10"/><circle cx="300" cy="50" r="20"/>
  </g>
</svg>
"""
HERO = (EXAMPLES / "hero_joints.json").read_bytes()
CHAR_CFG = yaml.safe_dump({"height": 600, "width": 400, "skeleton": [
    {"name": "root", "loc": [200, 300], "parent": None},
    *({"name": ad, "loc": [round(x), round(y)], "parent": "root"}
      for ad, canonical in ANIMATED_DRAWINGS_JOINTS.items()
      for x, y in [json.loads(HERO)["front"][canonical]])]}).encode()
MAPPING = b"""# canonical: source
left_shoulder: LeftArm
left_clavicle: LeftShoulder
head_top: null
pelvis: Hips
"""

NUMBERS = [b"\xc2\xb2", b"\xc2\xb3", b"1e-320", b"1e308", b"-1e309", b"nan", b"inf", b"0",
           b"-0", b"9" * 400, b"1e-9", b"0x10", b""]
HOSTILE = [b"[" * 100_000, b"{\"a\":" * 5000, b"<g>" * 3000, b"\xff\xfe", b"\x00",
           b"\xef\xbb\xbf", b"\xed\xa0\x80", b"- " * 2000, b"\n" * 3, b"JOINT", b"}", b"{"]
EDITS = st.lists(st.tuples(st.just("number"), st.floats(0, 1), st.sampled_from(NUMBERS))
                 | st.tuples(st.sampled_from(["replace", "insert", "cut"]), st.floats(0, 1),
                             st.sampled_from(HOSTILE) | st.binary(max_size=6)),
                 min_size=1, max_size=3)


def _mutated(data: bytes, edits) -> bytes:
    for kind, where, payload in edits:
        at = int(where * len(data))
        if kind == "replace":
            data = data[:at] + payload + data[at + len(payload):]
        elif kind == "insert":
            data = data[:at] + payload + data[at:]
        elif kind == "cut":
            data = data[:at]
        else:  # the number nearest after ``at`` becomes ``payload``
            start = next((i for i in range(at, len(data)) if data[i:i + 1].isdigit()), None)
            if start is not None:
                end = start
                while end < len(data) and data[end:end + 1] in b"0123456789.eE-+":
                    end += 1
                data = data[:start] + payload + data[end:]
    return data


def _loads_or_input_error(read, path: Path, data: bytes) -> None:
    path.write_bytes(data)
    try:
        read(path)
    except InputError as error:
        assert "np." not in str(error), str(error)


def _case(tmp_path_factory, name):
    return tmp_path_factory.getbasetemp() / name


CASES = {"bvh": (read_bvh, BVH, "m.bvh"), "strokes_json": (read_strokes_json, STROKES, "s.json"),
         "strokes_svg": (read_strokes_svg, SVG, "s.svg"),
         "joints_json": (read_joints_file, HERO, "j.json"),
         "joints_yaml": (read_joints_file, CHAR_CFG, "char_cfg.yaml"),
         "joint_mapping_yaml": (read_joint_mapping, MAPPING, "map.yaml"),
         "joint_mapping_json": (read_joint_mapping,
                                json.dumps(yaml.safe_load(MAPPING)).encode(), "map.json")}


@pytest.mark.parametrize("reader", sorted(CASES))
@FUZZ
@given(edits=EDITS)
@example(edits=[("number", 0.02, b"9" * 400)])  # the reproducers, always tried
@example(edits=[("number", 0.5, b"9" * 400)])
@example(edits=[("number", 0.5, b"1e308"), ("number", 0.7, b"1e-320")])
@example(edits=[("number", 0.0, b"\xc2\xb2")])
@example(edits=[("insert", 0.5, b"[" * 100_000)])
@example(edits=[("insert", 0.5, b"\xff\xfe")])
def test_a_mutated_file_loads_or_is_an_input_error(tmp_path_factory, reader, edits):
    read, seed, name = CASES[reader]
    _loads_or_input_error(read, _case(tmp_path_factory, name), _mutated(seed, edits))


@FUZZ
@given(data=st.binary(max_size=300))
def test_any_bytes_in_any_reader(tmp_path_factory, data):
    for read, name in ((read_bvh, "b.bvh"), (read_strokes_json, "b.json"),
                       (read_strokes_svg, "b.svg"), (read_joints_file, "bj.json"),
                       (read_joints_file, "b.yaml"), (read_joint_mapping, "bm.yaml")):
        _loads_or_input_error(read, _case(tmp_path_factory, name), data)
