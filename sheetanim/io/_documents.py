"""Text documents (JSON, YAML, XML) read strictly: UTF-8 only, nesting and sizes capped.

Every reader of a JSON or YAML file goes through these, so a hostile or broken file ends in
one :class:`~sheetanim.errors.InputError` naming the file (and line), never in a
``RecursionError``, ``UnicodeDecodeError`` or a parser's own exception.
"""

from __future__ import annotations

import json
import os
import re
import xml.etree.ElementTree as ElementTree
from collections.abc import Callable
from pathlib import Path
from typing import Any

import defusedxml
import defusedxml.ElementTree as SafeElementTree
import numpy as np
import yaml

from sheetanim.errors import InputError

#: Deepest nesting of brackets accepted; real files nest a handful of levels.
MAX_NESTING = 64
#: Largest document read, in bytes (a project's contours are the biggest: a few MB).
MAX_BYTES = 256 * 1024 * 1024
_NESTING_CHUNK = 1 << 22
# Encodings whose name a UTF-8 file may declare (ASCII is a subset).
_UTF8_NAMES = (b"utf-8", b"utf8", b"us-ascii", b"ascii")
_ENCODING = re.compile(rb"(?:\xef\xbb\xbf)?\s*<\?xml[^>]*?\bencoding\s*=\s*[\"']([^\"']*)[\"']")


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


def parse_xml(data: bytes, path: str | os.PathLike | None, what: str) -> Any:
    """The root element of UTF-8 XML ``data``, parsed by defusedxml.

    Raises
    ------
    InputError
        Not UTF-8 or declaring another encoding (Python's parser would try any codec the
        declaration names: rot13, zlib...), entity declarations or external references
        (refused as unsafe), or XML that is not well-formed (with its line).
    """
    decode_utf8(data, path, what)
    declared = _ENCODING.match(data)
    if declared and declared.group(1).lower().replace(b"_", b"-") not in _UTF8_NAMES:
        name = declared.group(1)[:20].decode("ascii", "replace")
        raise InputError(f"the XML declaration names the encoding {name!r}; expected UTF-8",
                         path=path, line=1)
    try:
        return SafeElementTree.fromstring(data, forbid_dtd=False, forbid_entities=True,
                                          forbid_external=True)
    except defusedxml.DefusedXmlException as error:
        raise InputError(f"refused unsafe XML ({error})", path=path) from error
    except (LookupError, ValueError) as error:  # an encoding expat cannot use
        raise InputError(f"expected UTF-8 XML: {error}", path=path) from None
    except ElementTree.ParseError as error:
        line = error.position[0] if getattr(error, "position", None) else None
        raise InputError(f"expected well-formed XML: {error}", path=path,
                         line=line) from error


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
