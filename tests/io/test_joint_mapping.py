"""Reading user joint mapping files (JSON or YAML) and their errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from sheetanim.errors import InputError
from sheetanim.io.joint_mapping import read_joint_mapping


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_yaml_entries_lines_and_nulls(tmp_path: Path) -> None:
    path = write(tmp_path, "map.yaml",
                 "# comment\nleft_shoulder: LeftArm\nleft_clavicle: LeftShoulder\nhead_top: null\n")
    mapping = read_joint_mapping(path)
    assert dict(mapping) == {"left_shoulder": "LeftArm", "left_clavicle": "LeftShoulder",
                             "head_top": None}
    assert mapping.lines == {"left_shoulder": 2, "left_clavicle": 3, "head_top": 4}
    assert mapping.path == str(path)


def test_json_entries_and_lines(tmp_path: Path) -> None:
    path = write(tmp_path, "map.json", '{\n  "pelvis": "Hips",\n  "left_hand": "LeftHandEnd"\n}\n')
    mapping = read_joint_mapping(path)
    assert dict(mapping) == {"pelvis": "Hips", "left_hand": "LeftHandEnd"}
    assert mapping.lines == {"pelvis": 2, "left_hand": 3}


def test_empty_file_is_an_empty_mapping(tmp_path: Path) -> None:
    assert len(read_joint_mapping(write(tmp_path, "map.yml", ""))) == 0


@pytest.mark.parametrize(("name", "text", "line", "words"), [
    ("bad.json", '{\n "pelvis": "Hips",\n "neck" "Neck"\n}', 3, "not valid JSON"),
    ("bad.yaml", "pelvis: Hips\nneck: [Neck\nhead: Head\n", None, "not valid YAML"),
    ("list.yaml", "- pelvis\n- Hips\n", 1, "expected a mapping"),
    ("key.yaml", "pelvis: Hips\nleft_paw: LeftHand\n", 2, "'left_paw': not a canonical joint"),
    ("value.yaml", "pelvis: Hips\nneck: 3\n", 2, "'neck': expected a source joint name"),
    ("value.json", '{"pelvis": ["Hips"]}', 1, "'pelvis': expected a source joint name"),
])
def test_errors_name_the_file_line_and_entry(tmp_path: Path, name: str, text: str,
                                             line: int | None, words: str) -> None:
    path = write(tmp_path, name, text)
    with pytest.raises(InputError) as caught:
        read_joint_mapping(path)
    assert caught.value.path == str(path)
    assert words in str(caught.value)
    if line is not None:
        assert caught.value.line == line


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read joint mapping file"):
        read_joint_mapping(tmp_path / "absent.yaml")
