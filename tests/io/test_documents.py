"""Hostile JSON and YAML end in one InputError naming the file, quickly."""

import time

import pytest

from sheetanim.errors import InputError
from sheetanim.io._documents import MAX_NESTING, parse_json, parse_yaml, read_text


@pytest.mark.parametrize("parse", [parse_json, parse_yaml])
@pytest.mark.parametrize("text", ["[" * 100_000, "{\"a\": " * 100_000, "1" * 5000])
def test_deep_nesting_and_huge_numbers_are_refused_fast(parse, text):
    start = time.perf_counter()
    with pytest.raises(InputError) as caught:
        parse(text, "bad.txt", "test file")
    assert time.perf_counter() - start < 0.5
    assert "bad.txt" in str(caught.value)


def test_ordinary_nesting_is_read():
    text = "[" * MAX_NESTING + "]" * MAX_NESTING
    assert parse_json(text, None, "test") == parse_yaml(text, None, "test")


def test_text_must_be_utf8_and_a_bom_is_dropped(tmp_path):
    good = tmp_path / "good.json"
    good.write_bytes(b"\xef\xbb\xbf[1, 2]")
    assert parse_json(read_text(good, "test"), good, "test") == [1, 2]
    bad = tmp_path / "bad.json"
    bad.write_bytes(b'{"name":\n "\xff\xfe"}')
    with pytest.raises(InputError, match="UTF-8") as caught:
        read_text(bad, "test file")
    assert caught.value.line == 2
    with pytest.raises(InputError, match="cannot read"):
        read_text(tmp_path / "missing.json", "test file")


def test_nesting_is_counted_across_the_whole_document():
    # Counted in chunks of 4 MB: the depth reached in one carries into the next.
    filler = '"' + "x" * (5 << 20) + '"'
    deep = "[" * 40 + filler + "," + "[" * (MAX_NESTING - 39)
    with pytest.raises(InputError, match="nests brackets"):
        parse_json(deep, "deep.json", "file")
    shallow = "[" * 40 + filler + "," + "[" * 20 + "]" * 60
    assert isinstance(parse_json(shallow, "ok.json", "file"), list)
