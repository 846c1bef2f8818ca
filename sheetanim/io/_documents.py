"""Text documents (JSON, YAML) read strictly: UTF-8 only, nesting and sizes capped.

Every reader of a JSON or YAML file goes through these, so a hostile or broken file ends in
one :class:`~sheetanim.errors.InputError` naming the file (and line), never in a
``RecursionError``, ``UnicodeDecodeError`` or a parser's own exception.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from sheetanim.errors import InputError

#: Deepest nesting of brackets accepted; real files nest a handful of levels.
MAX_NESTING = 64
#: Largest document read, in bytes (a project's contours are the biggest: a few MB).
MAX_BYTES = 256 * 1024 * 1024
_NESTING_CHUNK = 1 << 22


def read_text(path: str | os.PathLike, what: str) -> str:
    """The UTF-8 text of ``path`` (a byte-order mark dropped).

    Parameters
    ----------
    path : str or PathLike
    what : str
        What the file is, for messages (``'joints file'``).

    Raises
    ------
    InputError
        Unreadable, too big, or not UTF-8.
    """
    return decode_utf8(read_bytes(path, what), Path(path), what)


def read_bytes(path: str | os.PathLike, what: str, limit: int = MAX_BYTES) -> bytes:
    """The bytes of ``path``, refused when over ``limit`` before any is read.

    Raises
    ------
    InputError
        Unreadable or too big.
    """
    path = Path(path)
    try:
        if path.stat().st_size > limit:
            raise InputError(f"{what} is over {limit // 2**20} MB", path=path)
        return path.read_bytes()
    except OSError as error:
        raise InputError(f"cannot read {what}: {error.strerror or error}", argument="path",
                         path=path) from None


def decode_utf8(raw: bytes, path: str | os.PathLike | None, what: str) -> str:
    """``raw`` decoded as UTF-8 (a byte-order mark dropped).

    Raises
    ------
    InputError
        Not UTF-8, naming the first bad byte and its line.
    """
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        line = raw[:error.start].count(b"\n") + 1
        raise InputError(f"expected UTF-8 text in the {what} (byte {error.start} is not)",
                         path=path, line=line) from None


def parse_json(text: str, path: str | os.PathLike | None, what: str,
               parse_constant: Callable[[str], Any] | None = None) -> Any:
    """``json.loads(text)`` with every failure an :class:`InputError` naming ``path``.

    ``parse_constant`` is passed on (e.g. to refuse ``NaN`` and ``Infinity``).
    """
    _check_nesting(text, path, what)
    try:
        return json.loads(text, parse_constant=parse_constant)
    except json.JSONDecodeError as error:
        raise InputError(f"not valid JSON in the {what}: {error.msg}", path=path,
                         line=error.lineno) from None
    except (ValueError, RecursionError) as error:  # e.g. a 5000-digit integer
        raise InputError(f"not valid JSON in the {what}: {str(error)[:120]}",
                         path=path) from None


def parse_yaml(text: str, path: str | os.PathLike | None, what: str) -> Any:
    """``yaml.safe_load(text)`` with every failure an :class:`InputError` naming ``path``."""
    _check_nesting(text, path, what)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        problem = getattr(error, "problem", None) or str(error)
        raise InputError(f"not valid YAML in the {what}: {problem}", path=path,
                         line=None if mark is None else mark.line + 1) from None
    except (ValueError, RecursionError) as error:
        raise InputError(f"not valid YAML in the {what}: {str(error)[:120]}",
                         path=path) from None


def _check_nesting(text: str, path: str | os.PathLike | None, what: str) -> None:
    """Refuse brackets nested deeper than :data:`MAX_NESTING`, before any parser recurses.

    Brackets inside strings count too: a real file never has 64 open ones in a row.
    """
    # UTF-8 bytes (brackets are ASCII, and no other character's bytes are), in chunks: a
    # 100 MB document took 10 s and 2 GB as one UTF-32 array.
    data = text.encode("utf-8")
    depth = 0
    for start in range(0, len(data), _NESTING_CHUNK):
        codes = np.frombuffer(data, np.uint8, min(_NESTING_CHUNK, len(data) - start), start)
        step = (codes == ord("[")).astype(np.int32)
        step += codes == ord("{")
        step -= codes == ord("]")
        step -= codes == ord("}")
        running = np.cumsum(step, dtype=np.int64)
        if depth + running.max() > MAX_NESTING:
            raise InputError(f"the {what} nests brackets more than {MAX_NESTING} deep",
                             path=path)
        depth += int(running[-1])
