"""Read a user's joint mapping file: ``{canonical joint: source joint}`` as JSON or YAML.

Example (YAML)::

    left_shoulder: LeftArm      # the canonical shoulder joint is the source's upper arm
    left_clavicle: LeftShoulder
    head_top: null              # the source has no head-top joint; do not guess one

Entries override the automatic match of :func:`sheetanim.motion.map_joint_names`; only the
joints that need it have to be listed.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

import yaml

from sheetanim.errors import InputError
from sheetanim.io._documents import parse_json, parse_yaml, read_text
from sheetanim.skeleton import CANONICAL_JOINTS


@dataclass(frozen=True, eq=False)
class JointMappingFile(Mapping):
    """The entries of a joint mapping file, a read-only mapping that remembers where they were.

    Parameters
    ----------
    entries : dict of str to str or None
        Canonical joint name -> source joint name; ``None`` marks a joint the source lacks.
    path : str, optional
        The file read.
    lines : dict of str to int
        1-based line of each entry in ``path``, for error messages.
    """

    entries: dict[str, str | None]
    path: str | None = None
    lines: dict[str, int] = field(default_factory=dict)

    def __getitem__(self, key: str) -> str | None:
        return self.entries[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.entries)

    def __len__(self) -> int:
        return len(self.entries)


def _yaml_lines(text: str) -> dict[str, int]:
    node = yaml.compose(text, Loader=yaml.SafeLoader)
    if not isinstance(node, yaml.MappingNode):
        return {}
    return {str(k.value): k.start_mark.line + 1 for k, _ in node.value}


def _json_lines(text: str, keys: list[str]) -> dict[str, int]:
    lines = {}
    for key in keys:
        match = re.search(r'"' + re.escape(json.dumps(key)[1:-1]) + r'"\s*:', text)
        if match:
            lines[key] = text.count("\n", 0, match.start()) + 1
    return lines


def parse_joint_mapping(text: str, path: str | os.PathLike | None = None) -> JointMappingFile:
    """Parse joint mapping text; JSON when ``path`` ends in ``.json``, else YAML.

    Raises
    ------
    InputError
        For a syntax error (with its line), a document that is not a mapping, a key that is
        not a canonical joint or a value that is not a joint name or null (with the entry's
        line).
    """
    where = None if path is None else str(path)
    as_json = where is not None and where.lower().endswith(".json")
    data = (parse_json if as_json else parse_yaml)(text, where, "joint mapping")
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError("expected a mapping of canonical joint names to source joint names, "
                         f"found {type(data).__name__}", path=where, line=1)
    keys = [str(k) for k in data]
    lines = _json_lines(text, keys) if as_json else _yaml_lines(text)
    entries: dict[str, str | None] = {}
    for key, value in data.items():
        name = str(key)
        if name not in CANONICAL_JOINTS:
            raise InputError(f"entry {name!r}: not a canonical joint; expected one of "
                             f"{', '.join(CANONICAL_JOINTS)}", path=where, line=lines.get(name))
        if value is not None and not (isinstance(value, str) and value.strip()):
            raise InputError(f"entry {name!r}: expected a source joint name or null, found "
                             f"{value!r}", path=where, line=lines.get(name))
        entries[name] = value
    return JointMappingFile(entries=entries, path=where, lines=lines)


def read_joint_mapping(path: str | os.PathLike) -> JointMappingFile:
    """Read a joint mapping file (``.json``, else YAML); see :func:`parse_joint_mapping`."""
    return parse_joint_mapping(read_text(path, "joint mapping file"), path)
