"""Exact reading and writing of Biovision BVH motion files (parse and serialise only).

The reader accepts any per-joint channel order and any subset of the six channels on any
joint, End Sites, tabs, CRLF line ends, blank lines and extra whitespace. Frame lines are
parsed in chunks of :data:`_CHUNK_LINES` lines with :func:`numpy.loadtxt`, so cost is linear in
file size; a line-by-line pass runs only to name the line of an error.

Rules the reader applies (documented because files in the wild disagree):

* Keywords (``HIERARCHY``, ``ROOT``, ``JOINT``, ``End Site``, ``OFFSET``, ``CHANNELS``,
  ``MOTION``, ``Frames:``, ``Frame Time:``) are matched case-insensitively; a ``{`` may end the
  ``ROOT``/``JOINT``/``End Site`` line instead of standing on its own line. Channel names are
  matched case-insensitively and stored in canonical spelling (``'Xrotation'``).
* A joint name is the rest of its line, tokens joined by one space; names must be unique.
* Every joint needs exactly one ``OFFSET``; ``CHANNELS`` is optional (no channels); a joint
  holds at most one End Site. Several ``ROOT`` blocks are allowed.
* The number of frame lines must equal ``Frames:`` exactly. Fewer is an error naming the
  last line of the file; more is an error naming the first surplus line (an exporter that
  miscounts frames is more likely broken than a user who wants the surplus silently dropped).
* Every value must be a finite number; NaN or infinity is an error naming its line.

The writer emits the standard layout Blender's importer reads, numbers as ``%.10g``
(relative error below 5e-11, so joint positions round-trip far inside 1e-6 m).
"""

from __future__ import annotations

import os
import re
import warnings
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, replace
from functools import cached_property
from itertools import islice
from pathlib import Path

import numpy as np

from sheetanim.errors import InputError
from sheetanim.io.atomic import atomic_path

#: The six BVH channel names, canonical spelling.
CHANNEL_NAMES: tuple[str, ...] = (
    "Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation",
)
_CANONICAL_CHANNEL = {name.lower(): name for name in CHANNEL_NAMES}
_CHUNK_LINES = 8192
_NUMBER_FORMAT = "%.10g"
_FRAMES = re.compile(r"frames:\s*(\S+)$", re.IGNORECASE)
_FRAME_TIME = re.compile(r"frame\s+time:\s*(\S+)$", re.IGNORECASE)
# Counts are ASCII digits only: str.isdigit() also accepts '²', which int() refuses.
_COUNT = re.compile(r"[0-9]{1,9}")
#: Frame times a motion file can mean (10 kHz to one frame a minute), in seconds.
FRAME_TIME_RANGE: tuple[float, float] = (1e-4, 60.0)
#: Longest joint name accepted (name matching looks at every part of a name).
MAX_NAME_LENGTH = 200
#: Largest offset or channel value accepted (file units; 1e7 cm is 100 km).
MAX_VALUE = 1e7


@dataclass(frozen=True, eq=False)
class BvhData:
    """The content of one BVH file, in file units and file order.

    Parameters
    ----------
    names : tuple of str, length J
        Joint names in file order. End Sites are not joints.
    parents : (J,) int64
        Parent index of each joint, -1 for a root; parents precede their children.
    offsets : (J, 3) float64
        ``OFFSET`` of each joint from its parent, file units.
    channels : tuple of tuple of str, length J
        Channel names of each joint in file order, e.g. ``('Xposition', 'Yposition',
        'Zposition', 'Zrotation', 'Xrotation', 'Yrotation')``; may be empty.
    end_sites : (J, 3) float64
        ``OFFSET`` of the End Site under each joint; NaN rows where a joint has none.
    frame_time : float
        Seconds per frame, positive.
    motion : (F, C) float64
        Channel values per frame, C = total channel count, columns in joint then channel order.
        Positions in file units, rotations in degrees.
    path : str, optional
        File the data came from.
    """

    names: tuple[str, ...]
    parents: np.ndarray
    offsets: np.ndarray
    channels: tuple[tuple[str, ...], ...]
    end_sites: np.ndarray
    frame_time: float
    motion: np.ndarray
    path: str | None = None

    def __post_init__(self) -> None:
        names = tuple(str(name) for name in self.names)
        count = len(names)
        parents = np.asarray(self.parents, dtype=np.int64).reshape(-1)
        offsets = np.asarray(self.offsets, dtype=np.float64)
        end_sites = np.asarray(self.end_sites, dtype=np.float64)
        motion = np.asarray(self.motion, dtype=np.float64)
        channels = tuple(tuple(str(c) for c in joint) for joint in self.channels)
        if len(set(names)) != count:
            raise InputError("joint names must be unique", argument="names", path=self.path)
        if parents.shape != (count,):
            raise InputError(f"expected shape ({count},), got {parents.shape}",
                             argument="parents", path=self.path)
        if np.any(parents >= np.arange(count)) or np.any(parents < -1):
            raise InputError("each parent must be -1 or the index of an earlier joint",
                             argument="parents", path=self.path)
        for argument, array in (("offsets", offsets), ("end_sites", end_sites)):
            if array.shape != (count, 3):
                raise InputError(f"expected shape ({count}, 3), got {array.shape}",
                                 argument=argument, path=self.path)
        if not np.isfinite(offsets).all():
            raise InputError("offsets must be finite", argument="offsets", path=self.path)
        if offsets.size and np.abs(offsets).max() > MAX_VALUE:
            raise InputError(f"offsets must be at most {MAX_VALUE:g} in size, found "
                             f"{np.abs(offsets).max():g}", argument="offsets", path=self.path)
        if len(channels) != count:
            raise InputError(f"expected {count} channel tuples, got {len(channels)}",
                             argument="channels", path=self.path)
        for name, joint in zip(names, channels, strict=True):
            if any(c not in CHANNEL_NAMES for c in joint) or len(set(joint)) != len(joint):
                raise InputError(f"joint {name!r}: channels {joint} must be distinct names "
                                 f"from {CHANNEL_NAMES}", argument="channels", path=self.path)
        width = sum(len(joint) for joint in channels)
        if motion.ndim != 2 or motion.shape[1] != width:
            raise InputError(f"expected shape (frames, {width}), got {motion.shape}",
                             argument="motion", path=self.path)
        if not np.isfinite(motion).all():
            raise InputError("motion values must be finite", argument="motion", path=self.path)
        if motion.size and np.abs(motion).max() > MAX_VALUE:
            raise InputError(f"motion values must be at most {MAX_VALUE:g} in size, found "
                             f"{np.abs(motion).max():g}", argument="motion", path=self.path)
        frame_time = float(self.frame_time)
        if not (np.isfinite(frame_time) and frame_time > 0):
            raise InputError(f"frame time must be a positive number, got {self.frame_time!r}",
                             argument="frame_time", path=self.path)
        for field_name, value in (("names", names), ("parents", parents), ("offsets", offsets),
                                  ("channels", channels), ("end_sites", end_sites),
                                  ("motion", motion), ("frame_time", frame_time)):
            object.__setattr__(self, field_name, value)

    def __len__(self) -> int:
        return len(self.names)

    @cached_property
    def frames(self) -> int:
        """Number of frames F."""
        return int(self.motion.shape[0])

    @cached_property
    def fps(self) -> float:
        """Frames per second, ``1 / frame_time``."""
        return 1.0 / self.frame_time

    @cached_property
    def channel_starts(self) -> np.ndarray:
        """(J,) int64: first ``motion`` column of each joint."""
        counts = np.array([len(joint) for joint in self.channels], dtype=np.int64)
        return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)

    @cached_property
    def channel_slices(self) -> tuple[slice, ...]:
        """``motion`` columns of each joint, as slices."""
        return tuple(slice(int(start), int(start) + len(joint))
                     for start, joint in zip(self.channel_starts, self.channels, strict=True))

    @cached_property
    def has_end_site(self) -> np.ndarray:
        """(J,) bool: whether each joint holds an End Site."""
        return ~np.isnan(self.end_sites).any(axis=1)

    @cached_property
    def _index_of(self) -> dict[str, int]:
        return {name: index for index, name in enumerate(self.names)}

    def joint_index(self, name: str) -> int:
        """Index of the joint called ``name``; InputError naming the joints when absent."""
        try:
            return self._index_of[name]
        except KeyError:
            raise InputError(f"no joint {name!r}; joints are {', '.join(self.names)}",
                             argument="name", path=self.path) from None

    def with_motion(self, motion: np.ndarray, frame_time: float | None = None) -> BvhData:
        """Same hierarchy with new channel values ``(F', C)`` and optionally a new frame time."""
        return replace(self, motion=motion,
                       frame_time=self.frame_time if frame_time is None else frame_time)


class _Source:
    """Lines with 1-based numbering and errors that name the file and line."""

    def __init__(self, lines: Iterable[str], path: str | None) -> None:
        self.lines = iter(lines)
        self.path = path
        self.number = 0

    def tokens(self) -> list[str] | None:
        """Tokens of the next non-blank line, or None at the end of the input."""
        for line in self.lines:
            self.number += 1
            tokens = line.split()
            if tokens:
                return tokens
        return None

    def error(self, message: str, line: int | None = None) -> InputError:
        return InputError(message, path=self.path, line=self.number if line is None else line)


def _numbers(tokens: list[str], count: int, source: _Source, what: str) -> list[float]:
    if len(tokens) != count:
        raise source.error(f"expected {count} numbers after {what}, found {len(tokens)}")
    try:
        values = [float(token) for token in tokens]
    except ValueError:
        raise source.error(f"expected {count} numbers after {what}, found "
                           f"{' '.join(tokens)!r}") from None
    if not all(np.isfinite(values)):
        raise source.error(f"{what} values must be finite, found {' '.join(tokens)!r}")
    return values


def _block_name(tokens: list[str], source: _Source, keyword: str) -> tuple[str, bool]:
    """Name after ROOT/JOINT and whether the line also opens the block with '{'."""
    opens = tokens[-1] == "{"
    name_tokens = tokens[1:-1] if opens else tokens[1:]
    if not name_tokens:
        raise source.error(f"expected a joint name after {keyword}")
    name = " ".join(name_tokens)
    if len(name) > MAX_NAME_LENGTH:
        raise source.error(f"expected a joint name of at most {MAX_NAME_LENGTH} characters, "
                           f"found {len(name)}")
    return name, opens


def _parse_channels(tokens: list[str], source: _Source) -> tuple[str, ...]:
    if len(tokens) < 2 or not _COUNT.fullmatch(tokens[1]):
        raise source.error("expected 'CHANNELS <count> <names...>'")
    count = int(tokens[1])
    if len(tokens) - 2 != count:
        raise source.error(f"CHANNELS declares {count} channels but lists {len(tokens) - 2}")
    names = []
    for token in tokens[2:]:
        name = _CANONICAL_CHANNEL.get(token.lower())
        if name is None:
            raise source.error(f"unknown channel {token!r}; expected one of "
                               f"{', '.join(CHANNEL_NAMES)}")
        if name in names:
            raise source.error(f"channel {name} listed twice")
        names.append(name)
    return tuple(names)


class _Block:
    """An open ``{ ... }`` block: a joint, or the End Site of ``joint`` when ``end_site``."""

    __slots__ = ("end_site", "has_channels", "has_offset", "joint")

    def __init__(self, joint: int, end_site: bool) -> None:
        self.joint = joint
        self.end_site = end_site
        self.has_offset = False
        self.has_channels = False


def _parse_hierarchy(source: _Source) -> dict:
    """Hand-written recursive-descent parser, kept iterative so deep rigs cannot overflow."""
    tokens = source.tokens()
    if tokens is None:
        raise source.error("empty file; expected 'HIERARCHY'", line=max(source.number, 1))
    if [t.upper() for t in tokens] != ["HIERARCHY"]:
        raise source.error(f"expected 'HIERARCHY', found {' '.join(tokens)[:40]!r}")
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[tuple[str, ...]] = []
    end_sites: dict[int, list[float]] = {}
    seen: dict[str, int] = {}
    stack: list[_Block] = []
    pending: _Block | None = None  # a block whose '{' is still to come

    def new_joint(tokens: list[str], parent: int) -> _Block | None:
        name, opens = _block_name(tokens, source, tokens[0])
        if name in seen:
            raise source.error(f"joint name {name!r} already used at line {seen[name]}")
        seen[name] = source.number
        names.append(name)
        parents.append(parent)
        offsets.append([0.0, 0.0, 0.0])
        channels.append(())
        block = _Block(len(names) - 1, end_site=False)
        if opens:
            stack.append(block)
            return None
        return block

    while True:
        tokens = source.tokens()
        if tokens is None:
            expected = "'}'" if stack or pending else "'ROOT' or 'MOTION'"
            raise source.error(f"unexpected end of file; expected {expected}")
        key = tokens[0].upper()
        if pending is not None:
            if tokens != ["{"]:
                raise source.error(f"expected '{{', found {' '.join(tokens)[:40]!r}")
            stack.append(pending)
            pending = None
            continue
        if not stack:
            if key == "ROOT":
                pending = new_joint(tokens, -1)
            elif key == "MOTION" and len(tokens) == 1:
                break
            else:
                raise source.error(f"expected 'ROOT' or 'MOTION', found {' '.join(tokens)[:40]!r}")
            continue
        block = stack[-1]
        if key == "OFFSET":
            if block.has_offset:
                raise source.error("second OFFSET in one block")
            values = _numbers(tokens[1:], 3, source, "OFFSET")
            if block.end_site:
                end_sites[block.joint] = values
            else:
                offsets[block.joint] = values
            block.has_offset = True
        elif key == "}" and len(tokens) == 1:
            if not block.has_offset:
                raise source.error("block closed without an OFFSET")
            stack.pop()
        elif block.end_site:
            raise source.error(f"expected OFFSET or '}}' in End Site, found "
                               f"{' '.join(tokens)[:40]!r}")
        elif key == "CHANNELS":
            if block.has_channels:
                raise source.error("second CHANNELS line in one joint")
            channels[block.joint] = _parse_channels(tokens, source)
            block.has_channels = True
        elif key == "JOINT":
            pending = new_joint(tokens, block.joint)
        elif key == "END" and len(tokens) >= 2 and tokens[1].upper() == "SITE" \
                and tokens[2:] in ([], ["{"]):
            if block.joint in end_sites:
                raise source.error(f"second End Site under joint {names[block.joint]!r}")
            site = _Block(block.joint, end_site=True)
            end_sites[block.joint] = [np.nan] * 3
            if tokens[-1] == "{":
                stack.append(site)
            else:
                pending = site
        else:
            raise source.error(f"expected OFFSET, CHANNELS, JOINT, End Site or '}}', found "
                               f"{' '.join(tokens)[:40]!r}")
    if not names:
        raise source.error("no ROOT before MOTION")
    sites = np.full((len(names), 3), np.nan)
    for joint, values in end_sites.items():
        sites[joint] = values
    return dict(names=tuple(names), parents=np.array(parents, dtype=np.int64),
                offsets=np.array(offsets, dtype=np.float64), channels=tuple(channels),
                end_sites=sites)


def _header_value(source: _Source, pattern: re.Pattern, expected: str) -> str:
    tokens = source.tokens()
    if tokens is None:
        raise source.error(f"unexpected end of file; expected '{expected}'")
    match = pattern.match(" ".join(tokens))
    if match is None:
        raise source.error(f"expected '{expected}', found {' '.join(tokens)[:40]!r}")
    return match.group(1)


def _diagnose_block(chunk: list[str], first_line: int, width: int, source: _Source) -> None:
    """Name the first bad line of a chunk the fast parser refused (only runs on error)."""
    for number, line in enumerate(chunk, start=first_line):
        tokens = line.split()
        if not tokens:
            continue
        if len(tokens) != width:
            raise source.error(f"expected {width} values on a frame line (one per channel), "
                               f"found {len(tokens)}", line=number)
        for column, token in enumerate(tokens, start=1):
            try:
                value = float(token)
            except ValueError:
                raise source.error(f"value {column} is {token[:20]!r}; expected a number",
                                   line=number) from None
            if not np.isfinite(value):
                raise source.error(f"value {column} is {token!r}; expected a finite number",
                                   line=number)
    raise source.error("could not parse frame lines", line=first_line)


def _parse_block(chunk: list[str], first_line: int, width: int, source: _Source) -> np.ndarray:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # loadtxt warns when a chunk holds only blank lines
            block = np.loadtxt(chunk, dtype=np.float64, ndmin=2, comments=None)
    except ValueError:
        block = None
    if block is not None and block.size == 0:
        return np.empty((0, width))
    if block is None or block.shape[1] != width or not np.isfinite(block).all():
        _diagnose_block(chunk, first_line, width, source)
    return block


def _parse_motion(source: _Source, frames: int, width: int) -> np.ndarray:
    blocks = []
    parsed = 0
    while chunk := list(islice(source.lines, _CHUNK_LINES)):
        first_line = source.number + 1
        source.number += len(chunk)
        block = _parse_block(chunk, first_line, width, source)
        if parsed + len(block) > frames:
            surplus = frames - parsed  # index among this chunk's frame lines of the first extra
            filled = [n for n, line in enumerate(chunk, start=first_line) if line.strip()]
            raise source.error(f"more frame lines than the {frames} declared by 'Frames:'",
                               line=filled[surplus])
        blocks.append(block)
        parsed += len(block)
    if parsed < frames:
        raise source.error(f"file ends after {parsed} frame lines; 'Frames:' declares {frames}",
                           line=max(source.number, 1))
    return np.concatenate(blocks) if blocks else np.empty((0, width))


def parse_bvh(lines: Iterable[str], path: str | os.PathLike | None = None) -> BvhData:
    """Parse BVH text given as lines (with or without line ends).

    Parameters
    ----------
    lines : iterable of str
        The file's lines, consumed once, in order.
    path : str or PathLike, optional
        Named in errors and stored on the result.

    Raises
    ------
    InputError
        Naming the file, the 1-based line and what was expected.
    """
    path = None if path is None else str(path)
    source = _Source(lines, path)
    hierarchy = _parse_hierarchy(source)
    width = sum(len(joint) for joint in hierarchy["channels"])
    if width == 0:
        raise source.error("the hierarchy declares no channels")
    frames_text = _header_value(source, _FRAMES, "Frames: <count>")
    if not _COUNT.fullmatch(frames_text) or int(frames_text) < 1:
        raise source.error(f"expected a whole number of frames of at least 1, found "
                           f"{frames_text[:20]!r}")
    time_text = _header_value(source, _FRAME_TIME, "Frame Time: <seconds>")
    try:
        frame_time = float(time_text)
    except ValueError:
        frame_time = float("nan")
    low, high = FRAME_TIME_RANGE
    if not low <= frame_time <= high:  # NaN fails too
        raise source.error(f"expected a frame time between {low:g} and {high:g} seconds, "
                           f"found {time_text[:20]!r}")
    motion = _parse_motion(source, int(frames_text), width)
    return BvhData(**hierarchy, frame_time=frame_time, motion=motion, path=path)


def read_bvh(path: str | os.PathLike) -> BvhData:
    """Read a BVH file, streaming it line by line (CRLF and undecodable bytes tolerated).

    Raises
    ------
    InputError
        When the file is missing or malformed, naming the line and what was expected.
    """
    try:
        # Undecodable bytes become U+FFFD so binary garbage fails as a bad token on its line.
        # utf-8-sig: a byte-order mark written by some editors is not part of 'HIERARCHY'.
        with open(path, encoding="utf-8-sig", errors="replace", newline=None) as file:
            return parse_bvh(file, path=path)
    except OSError as error:
        raise InputError(f"cannot read BVH file: {error.strerror or error}",
                         argument="path", path=path) from None


def _depth_first(parents: np.ndarray) -> list[int]:
    children: list[list[int]] = [[] for _ in parents]
    roots = []
    for joint, parent in enumerate(parents):
        (roots if parent < 0 else children[parent]).append(joint)
    order: list[int] = []
    stack = roots[::-1]
    while stack:
        joint = stack.pop()
        order.append(joint)
        stack.extend(children[joint][::-1])
    return order


def _number_line(values: Iterable[float]) -> str:
    return " ".join(_NUMBER_FORMAT % value for value in values)


def format_bvh(data: BvhData) -> Iterator[str]:
    r"""Serialise ``data`` as BVH lines, one line per item, each ending in ``'\n'``.

    Joints are written depth first (file order when ``data`` came from a file); motion
    columns follow that order.
    """
    order = _depth_first(data.parents)
    children: list[list[int]] = [[] for _ in data.names]
    for joint in order:
        if data.parents[joint] >= 0:
            children[data.parents[joint]].append(joint)
    yield "HIERARCHY\n"
    # (joint, depth, closing) entries: a hand-rolled stack instead of recursion.
    stack: list[tuple[int, int, bool]] = [(j, 0, False) for j in order if data.parents[j] < 0][::-1]
    while stack:
        joint, depth, closing = stack.pop()
        pad = "\t" * depth
        if closing:
            if data.has_end_site[joint]:
                yield f"{pad}\tEnd Site\n"
                yield f"{pad}\t{{\n"
                yield f"{pad}\t\tOFFSET {_number_line(data.end_sites[joint])}\n"
                yield f"{pad}\t}}\n"
            yield f"{pad}}}\n"
            continue
        keyword = "ROOT" if data.parents[joint] < 0 else "JOINT"
        yield f"{pad}{keyword} {data.names[joint]}\n"
        yield f"{pad}{{\n"
        yield f"{pad}\tOFFSET {_number_line(data.offsets[joint])}\n"
        channels = data.channels[joint]
        yield f"{pad}\tCHANNELS {len(channels)}{''.join(' ' + c for c in channels)}\n"
        stack.append((joint, depth, True))
        stack.extend((child, depth + 1, False) for child in children[joint][::-1])
    yield "MOTION\n"
    yield f"Frames: {data.frames}\n"
    yield f"Frame Time: {_NUMBER_FORMAT % data.frame_time}\n"
    columns = np.concatenate([np.arange(data.channel_slices[j].start, data.channel_slices[j].stop)
                              for j in order]).astype(np.int64)
    row_format = " ".join([_NUMBER_FORMAT] * len(columns)) + "\n"
    for row in data.motion[:, columns].tolist():
        yield row_format % tuple(row)


def write_bvh(path: str | os.PathLike, data: BvhData) -> None:
    """Write ``data`` to ``path`` atomically (a temporary file beside it, then a rename)."""
    target = Path(path)
    if not isinstance(data, BvhData):
        raise InputError(f"expected BvhData, got {type(data).__name__}", argument="data")
    try:
        with atomic_path(target, suffix=".tmp") as temporary, open(
                temporary, "w", encoding="utf-8", newline="\n") as file:
            file.writelines(format_bvh(data))
    except OSError as error:
        raise InputError(f"cannot write {target}: {error.strerror or error}",
                         argument="path", path=target) from None
