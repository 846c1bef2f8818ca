"""Fuzz the file readers with mutated real files: each case loads or is an InputError, fast.

Run from the repository root::

    .venv/bin/python benchmarks/fuzz_readers.py [--cases N] [--seed S] [--readers bvh,svg,...]

``N`` cases per reader (default 500), each a real file mutated by one to three of: byte and
bit flips, truncation, number substitution (``²``, ``1e-320``, ``1e308``, ``nan``, 5000
digits...), deep nesting (``[`` or ``<g>`` 65 to 100,000 deep), other text encodings and
non-UTF-8 bytes, line deletion/duplication/repetition (adding at most 1 MB: size caps are
tested on their own), token replacement, splicing two seeds. Seeds:

* BVH: ``motions/*.bvh`` and every ``.bvh`` under ``../shared/data/bvh``;
* stroke JSON and SVG: the bundled stroke styles (:func:`sheetanim.strokes.style_strokes`)
  written by the project's own writers, and a hand-written SVG using every element the reader
  knows (arcs, transforms, shapes, styles);
* joints JSON: ``examples/hero_joints.json`` and the bundled example's per-view joints; joints
  YAML: the AnimatedDrawings ``char_cfg.yaml`` files in ``../shared/data/drawings``;
* joint mapping (JSON and YAML): the automatic mapping of each shared BVH, written out;
* project folders: one file (``project.json``, a contour, a mask, the sheet, the registration)
  of the bundled example's registered project changed, the folder loaded.

Each case is written to a file and read with the reader's path function. Outcomes: ``loaded``,
``InputError`` (the project's one-line error), ``unhandled`` (any other exception: a bug),
``slow`` (over 2 s of this process's CPU time: wall time on a shared machine measures the
neighbours too; both are recorded); also ``numpy`` (cases that raised a numpy RuntimeWarning
such as overflow: implausible values let through) and ``np_repr`` (an error message showing
``np.float64(...)``).
Prints a table and writes ``benchmarks/results/fuzz_readers.json`` with the unhandled cases
(reader, seed, mutations, exception, where it was raised).
"""

from __future__ import annotations

import argparse
import atexit
import json
import random
import re
import shutil
import signal
import sys
import tempfile
import time
import traceback
import warnings
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
SLOW_S = 2.0
HARD_LIMIT_S = 20  # a case still running then is stopped (counted slow)
MAX_GROWTH = 1 << 20  # bytes a repeated line may add

NASTY_NUMBERS = ["²", "³", "١٢", "1e-320", "1e308", "-1e308", "1e309", "nan", "NaN", "inf",
                 "-inf", "0", "-0", "1e-9", "99999999999999999999", "9" * 400, "1" * 5000, "",
                 "1.2.3", "0x10", "1_000", "+-1", "٣", "\u00a01", "1e", "--5", "1" * 40 + ".5"]
NASTY_TOKENS = ["", "{", "}", "[", "]", "null", "[]", "{}", "true", '"', "'", "\x00", ":",
                "- ", "&", "<", ">", "\t", "\r", "#", "\\", "\ufeff", "JOINT", "End", "!!python"]


# ----------------------------------------------------------------------------- mutations


def _flip_bytes(rng: random.Random, data: bytes, kind: str) -> tuple[bytes, str]:
    out = bytearray(data)
    count = rng.randint(1, 8)
    for _ in range(count):
        if out:
            out[rng.randrange(len(out))] = rng.randrange(256)
    return bytes(out), f"flip {count} bytes"


def _flip_bits(rng: random.Random, data: bytes, kind: str) -> tuple[bytes, str]:
    out = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        if out:
            out[rng.randrange(len(out))] ^= 1 << rng.randrange(8)
    return bytes(out), "flip bits"


def _truncate(rng: random.Random, data: bytes, kind: str) -> tuple[bytes, str]:
    cut = rng.randrange(len(data) + 1)
    return data[:cut], f"truncate at {cut}"


_NUMBER = re.compile(rb"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def _numbers(rng: random.Random, data: bytes, kind: str) -> tuple[bytes, str]:
    spans = [m.span() for m in _NUMBER.finditer(data[:2_000_000])]
    if not spans:
        return data, "numbers (none)"
    chosen = sorted(rng.sample(spans, min(len(spans), rng.choice([1, 1, 2, 3, 20]))),
                    reverse=True)
    nasty = rng.choice(NASTY_NUMBERS)
    out = data
    for a, b in chosen:
        out = out[:a] + nasty.encode("utf-8") + out[b:]
    return out, f"{len(chosen)} numbers -> {nasty[:12]!r}"


def _nest(rng: random.Random, data: bytes, kind: str) -> tuple[bytes, str]:
    depth = rng.choice([65, 200, 1000, 100_000])
    at = rng.randrange(len(data) + 1)
    if kind == "svg":
        opener = b"<g>" * depth
    elif kind == "bvh":
        opener = b"JOINT j\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n" * min(depth, 5000)
    else:
        opener = rng.choice([b"[", b"{\"a\": ", b"- ", b"{a: "]) * depth
    return data[:at] + opener + data[at:], f"nest {depth} at {at}"


def _encoding(rng: random.Random, data: bytes, kind: str) -> tuple[bytes, str]:
    text = data.decode("utf-8", "replace")
    choice = rng.choice(["utf-16", "utf-16-be", "latin-1", "cp1252", "bom", "utf16bom",
                         "high", "nul", "surrogate"])
    if choice in ("utf-16", "utf-16-be"):
        return text.encode(choice), choice
    if choice in ("latin-1", "cp1252"):
        at = rng.randrange(len(text) + 1)
        return (text[:at] + "é°ü" + text[at:]).encode(choice, "replace"), choice
    if choice == "bom":
        return b"\xef\xbb\xbf" + data, "utf-8 bom"
    if choice == "utf16bom":
        return b"\xff\xfe" + data, "utf-16 bom on utf-8"
    at = rng.randrange(len(data) + 1)
    junk = {"high": bytes(rng.randrange(128, 256) for _ in range(rng.randint(1, 6))),
            "nul": b"\x00" * rng.randint(1, 4), "surrogate": b"\xed\xa0\x80"}[choice]
    return data[:at] + junk + data[at:], f"{choice} bytes at {at}"


def _lines(rng: random.Random, data: bytes, kind: str) -> tuple[bytes, str]:
    lines = data.split(b"\n")
    i = rng.randrange(len(lines))
    op = rng.choice(["delete", "duplicate", "swap", "repeat"])
    if op == "delete":
        del lines[i]
    elif op == "duplicate":
        lines.insert(i, lines[i])
    elif op == "swap":
        j = rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    else:  # at most MAX_GROWTH more bytes: the readers' size caps are tested on their own
        times = min(rng.choice([100, 3000]), max(2, MAX_GROWTH // (len(lines[i]) + 1)))
        lines[i:i + 1] = [lines[i]] * times
        op = f"repeat x{times}"
    return b"\n".join(lines), f"line {op} {i}"


def _token(rng: random.Random, data: bytes, kind: str) -> tuple[bytes, str]:
    spans = [m.span() for m in re.finditer(rb"[^\s,:{}\[\]<>\"=]+", data[:2_000_000])]
    if not spans:
        return data, "token (none)"
    a, b = rng.choice(spans)
    token = rng.choice(NASTY_TOKENS)
    return data[:a] + token.encode("utf-8") + data[b:], f"token -> {token!r}"


MUTATIONS = [_flip_bytes, _flip_bits, _truncate, _numbers, _numbers, _nest, _encoding, _lines,
             _token, _token]


def mutate(rng: random.Random, data: bytes, kind: str, others: list[bytes]
           ) -> tuple[bytes, list[str]]:
    """``data`` changed by one to three mutations (or spliced with another seed)."""
    done = []
    if others and rng.random() < 0.08:
        other = rng.choice(others)
        a, b = rng.randrange(len(data) + 1), rng.randrange(len(other) + 1)
        data = data[:a] + other[b:]
        done.append(f"splice {a}/{b}")
    for _ in range(rng.choice([1, 1, 2, 3])):
        data, what = rng.choice(MUTATIONS)(rng, data, kind)
        done.append(what)
    return data, done


# ----------------------------------------------------------------------------- seeds


def _bvh_seeds() -> list[tuple[str, bytes]]:
    paths = sorted((ROOT / "motions").glob("*.bvh")) + sorted((SHARED / "bvh").rglob("*.bvh"))
    return [(str(p.relative_to(p.parents[1])), p.read_bytes()) for p in paths]


def _stroke_sets():
    from sheetanim.strokes import STYLE_NAMES, style_strokes

    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    contour = np.c_[300 + 120 * np.cos(t), 400 + 330 * np.sin(t)]
    return [(name, style_strokes(name, contour)) for name in STYLE_NAMES if name != "line_art"]


HAND_SVG = """<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="400" height="300" viewBox="0 0 400 300">
  <g transform="translate(10,20) scale(1.5) rotate(15 5 5)" stroke="#202020" fill="none"
     style="stroke-width:2.5">
    <path id="a" d="M 10 10 L 90 40 l 10 20 H 150 v 30 h -20 V 60 Z"/>
    <path d="M10,80 C 40,10 65,10 95,80 S 150,150 180,80 Q 200 40 220 80 T 260 80"/>
    <path d="m 20 150 a 25 25 0 1 0 50 0 A 30 20 45 0 1 120 150 z"/>
    <line x1="5" y1="5" x2="60" y2="9" stroke="rgb(10, 20, 30)"/>
    <polyline points="1,1 20,30 40,10 60,45"/><polygon points="100,10 140,60 80,60"/>
    <rect x="200" y="10" width="50" height="30" rx="5"/><circle cx="300" cy="50" r="20"/>
    <ellipse cx="330" cy="200" rx="30" ry="12" transform="matrix(1 0.2 0 1 0 0) skewX(5)"/>
  </g>
</svg>
"""


def _strokes_json_seeds() -> list[tuple[str, bytes]]:
    from sheetanim.io.strokes_json import write_strokes_json

    seeds = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, strokes in _stroke_sets():
            path = Path(tmp) / f"{name}.json"
            write_strokes_json(path, strokes[:40])
            seeds.append((f"style {name}", path.read_bytes()))
    return seeds


def _strokes_svg_seeds() -> list[tuple[str, bytes]]:
    from sheetanim.io.svg_writer import format_strokes_svg

    seeds = [("hand-written", HAND_SVG.encode("utf-8"))]
    for name, strokes in _stroke_sets():
        for mode in ("centreline", "outline"):
            text = format_strokes_svg(strokes[:40], (600, 800), mode=mode)
            seeds.append((f"style {name} {mode}", text.encode("utf-8")))
    return seeds


def _joints_json_seeds() -> list[tuple[str, bytes]]:
    hero = (ROOT / "examples" / "hero_joints.json").read_bytes()
    front = {"front": json.loads(hero)["front"]}
    return [("examples/hero_joints.json", hero),
            ("hero front only", json.dumps(front, indent=1).encode())]


def _joints_yaml_seeds() -> list[tuple[str, bytes]]:
    paths = sorted((SHARED / "drawings").rglob("char_cfg.yaml"))
    return [(str(p.relative_to(SHARED)), p.read_bytes()) for p in paths]


def _mapping_seeds() -> list[tuple[str, bytes]]:
    import yaml

    from sheetanim.io.bvh import read_bvh
    from sheetanim.motion import map_joint_names

    seeds = []
    for path in sorted((SHARED / "bvh").rglob("*.bvh"))[:6]:
        data = read_bvh(path)
        mapping = dict(map_joint_names(data.names, data.parents).mapping)
        mapping["head_top"] = None
        seeds.append((f"{path.name} json", json.dumps(mapping, indent=1).encode()))
        seeds.append((f"{path.name} yaml", yaml.safe_dump(mapping).encode()))
    return seeds


_PROJECT: list[Path] = []  # the seed project folder, made once


def _project_folder() -> Path:
    """The bundled example as a registered project folder (``sheetanim init`` + ``register``)."""
    if not _PROJECT:
        import contextlib
        import io

        from sheetanim.cli import main

        home = tempfile.mkdtemp(prefix="fuzz-project-")
        atexit.register(shutil.rmtree, home, ignore_errors=True)
        folder = Path(home) / "hero.sheetanim"
        with contextlib.redirect_stdout(io.StringIO()):
            for argv in (["init", str(ROOT / "examples" / "hero_sheet.png"), "-o", str(folder),
                          "--joints", str(ROOT / "examples" / "hero_joints.json")],
                         ["register", str(folder)]):
                if main(argv) != 0:
                    raise SystemExit(f"could not make the seed project: {argv[0]} failed")
        _PROJECT.append(folder)
    return _PROJECT[0]


def _project_seeds() -> list[tuple[str, bytes]]:
    folder = _project_folder()
    return [(p.relative_to(folder).as_posix(), p.read_bytes())
            for p in sorted(folder.rglob("*")) if p.is_file()]


@dataclass(frozen=True)
class _Reader:
    """A reader under test: ``read(path)``, its seed files, how cases are named and mutated.

    ``folder``: the seeds are the files of one folder (a project); a case changes one of them
    in a copy of the folder and reads the folder.
    """

    read: Callable
    seeds: Callable[[], list[tuple[str, bytes]]]
    suffix: str
    kind: str
    folder: bool = False


def _readers() -> dict[str, _Reader]:
    """The readers by name."""
    from sheetanim.io.bvh import read_bvh
    from sheetanim.io.joint_mapping import read_joint_mapping
    from sheetanim.io.joints_file import read_joints_file
    from sheetanim.io.project_file import load_project
    from sheetanim.io.strokes_json import read_strokes_json
    from sheetanim.io.strokes_svg import read_strokes_svg

    return {"bvh": _Reader(read_bvh, _bvh_seeds, ".bvh", "bvh"),
            "strokes_json": _Reader(read_strokes_json, _strokes_json_seeds, ".json", "json"),
            "strokes_svg": _Reader(read_strokes_svg, _strokes_svg_seeds, ".svg", "svg"),
            "joints_json": _Reader(read_joints_file, _joints_json_seeds, ".json", "json"),
            "joints_yaml": _Reader(read_joints_file, _joints_yaml_seeds, ".yaml", "yaml"),
            "joint_mapping": _Reader(read_joint_mapping, _mapping_seeds, "", "json"),
            "project": _Reader(load_project, _project_seeds, ".sheetanim", "json", True)}


# ----------------------------------------------------------------------------- running


class _HardLimit(Exception):
    pass


def _alarm(signum, frame):
    raise _HardLimit


def _where(exc: BaseException) -> str:
    """The innermost frame of the traceback inside sheetanim (else the innermost)."""
    frames = traceback.extract_tb(exc.__traceback__)
    ours = [f for f in frames if "/sheetanim/" in f.filename] or frames
    f = ours[-1]
    return f"{Path(f.filename).name}:{f.lineno} {f.name}" if f else "?"


def run_case(read: Callable, path: Path) -> tuple[str, float, float, bool, str | None]:
    """``(outcome, cpu_seconds, wall_seconds, numpy_warned, detail)`` of reading ``path``."""
    from sheetanim.errors import InputError

    start, cpu_start = time.perf_counter(), time.process_time()
    signal.alarm(HARD_LIMIT_S)
    detail = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with np.errstate(over="warn", divide="warn", invalid="warn"):  # underflow is harmless
            try:
                read(path)
                outcome = "loaded"
            except InputError as exc:
                outcome = "InputError"
                if "np." in str(exc):
                    detail = f"np repr: {str(exc)[:200]}"
            except _HardLimit:
                outcome = "slow"
            except Exception as exc:
                outcome = "unhandled"
                detail = f"{type(exc).__name__}: {str(exc)[:200]} @ {_where(exc)}"
            finally:
                signal.alarm(0)
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    if cpu > SLOW_S and outcome != "unhandled":
        outcome = "slow"
    numpy = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    if numpy and detail is None:
        detail = (f"RuntimeWarning: {numpy[0].message} @ {Path(numpy[0].filename).name}:"
                  f"{numpy[0].lineno}")
    return outcome, cpu, seconds, bool(numpy), detail


def fuzz(name: str, cases: int, seed: int, tmp: Path) -> dict:
    """``cases`` mutated files for reader ``name``; the tally and the failures."""
    reader = _readers()[name]
    seeds = reader.seeds()
    if not seeds:
        return {"cases": 0, "note": "no seed files"}
    if reader.folder:
        case_folder = tmp / f"{name}{reader.suffix}"
        shutil.copytree(_project_folder(), case_folder)
    rng = random.Random(f"{seed}:{name}")
    tally: Counter = Counter()
    failures, slowest, slowest_wall = [], 0.0, 0.0
    for n in range(cases):
        label, data = rng.choice(seeds)
        mutated, how = mutate(rng, data, reader.kind, [d for _, d in seeds])
        if reader.folder:
            path = case_folder
            (case_folder / label).write_bytes(mutated)
        else:
            suffix = reader.suffix or (".yaml" if label.endswith("yaml") else ".json")
            path = tmp / f"{name}_{n % 4}{suffix}"
            path.write_bytes(mutated)
        outcome, cpu, seconds, numpy_warned, detail = run_case(reader.read, path)
        if reader.folder:
            (case_folder / label).write_bytes(data)
        tally[outcome] += 1
        tally["numpy"] += numpy_warned
        slowest, slowest_wall = max(slowest, cpu), max(slowest_wall, seconds)
        if detail is not None and detail.startswith("np repr"):
            tally["np_repr"] += 1
        if outcome in ("unhandled", "slow") or detail is not None:
            failures.append({"case": n, "seed": label, "mutations": how, "outcome": outcome,
                             "cpu_s": round(cpu, 3), "wall_s": round(seconds, 3),
                             "detail": detail})
    return {"cases": cases, "seeds": len(seeds), **{k: tally[k] for k in
            ("loaded", "InputError", "unhandled", "slow", "numpy", "np_repr")},
            "slowest_cpu_s": round(slowest, 3), "slowest_wall_s": round(slowest_wall, 3),
            "failures": failures[:200]}


def main() -> int:
    """Fuzz the readers asked, print the table, write the results; 1 if any case failed."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", type=int, default=500, help="cases per reader")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--readers", default=",".join(_readers()),
                        help="comma-separated among " + ", ".join(_readers()))
    args = parser.parse_args()
    signal.signal(signal.SIGALRM, _alarm)
    results = {}
    header = f"{'reader':<14}{'cases':>7}{'loaded':>8}{'InputError':>11}{'unhandled':>10}" \
             f"{'>2 s':>6}{'numpy':>7}{'np repr':>8}{'max cpu s':>10}{'max wall s':>11}"
    print(header)
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.readers.split(","):
            start = time.perf_counter()
            r = fuzz(name.strip(), args.cases, args.seed, Path(tmp))
            r["seconds"] = round(time.perf_counter() - start, 1)
            results[name] = r
            if r["cases"]:
                print(f"{name:<14}{r['cases']:>7}{r['loaded']:>8}{r['InputError']:>11}"
                      f"{r['unhandled']:>10}{r['slow']:>6}{r['numpy']:>7}{r['np_repr']:>8}"
                      f"{r['slowest_cpu_s']:>10.2f}{r['slowest_wall_s']:>11.2f}", flush=True)
            for failure in r.get("failures", [])[:5]:
                print(f"    {failure['outcome']}: {failure['seed']} {failure['mutations']}: "
                      f"{failure['detail']}")
    out = ROOT / "benchmarks" / "results" / "fuzz_readers.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"cases_per_reader": args.cases, "seed": args.seed,
                               "readers": results}, indent=1, ensure_ascii=True) + "\n")
    print(f"wrote {out.relative_to(ROOT)}")
    return 1 if any(r.get("unhandled") or r.get("slow") for r in results.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
