"""BVH parse and forward-kinematics speed on the largest shared BVH file.

Run from the repository root: ``.venv/bin/python benchmarks/bench_bvh.py``. Shared data is
``../shared/data`` or ``$SHEETANIM_SHARED_DATA``. Prints a table and writes
``benchmarks/results/bvh.json``. Linear scaling is checked by parsing the file's motion
repeated 1x and 4x in memory: the time ratio should be close to 4.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from sheetanim.io.bvh import format_bvh, parse_bvh, read_bvh
from sheetanim.motion import local_rotations, world_positions

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("SHEETANIM_SHARED_DATA", ROOT.parent / "shared" / "data"))
REPEATS = 3


def best_time(function, repeats: int = REPEATS) -> float:
    """Shortest wall time of ``repeats`` calls, seconds."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def repeated_motion(lines: list[str], factor: int) -> list[str]:
    """The file's lines with its frame lines repeated ``factor`` times and Frames: updated."""
    motion_at = next(i for i, line in enumerate(lines) if line.strip().upper() == "MOTION")
    header, frames = lines[: motion_at + 3], lines[motion_at + 3:]
    header[motion_at + 1] = f"Frames: {len(frames) * factor}\n"
    return header + frames * factor


def main() -> None:
    """Run the benchmark and write its results."""
    files = sorted((SHARED / "bvh").rglob("*.bvh"))
    if not files:
        raise SystemExit(f"no BVH files under {SHARED / 'bvh'}")
    path = max(files, key=lambda p: p.stat().st_size)
    megabytes = path.stat().st_size / 1e6
    data = read_bvh(path)
    parse_s = best_time(lambda: read_bvh(path))
    rotations_s = best_time(lambda: local_rotations(data))
    positions_s = best_time(lambda: world_positions(data, end_sites=True))
    write_s = best_time(lambda: sum(1 for _ in format_bvh(data)))
    lines = path.read_text().splitlines(keepends=True)
    once, four = repeated_motion(lines, 1), repeated_motion(lines, 4)
    once_s = best_time(lambda: parse_bvh(once))
    four_s = best_time(lambda: parse_bvh(four))
    result = {
        "file": path.name, "megabytes": round(megabytes, 3), "frames": data.frames,
        "joints": len(data), "channels": int(data.motion.shape[1]),
        "read_s": parse_s, "read_mb_per_s": megabytes / parse_s,
        "read_frames_per_s": data.frames / parse_s,
        "local_rotations_s": rotations_s, "world_positions_s": positions_s,
        "world_positions_frames_per_s": data.frames / positions_s,
        "format_s": write_s,
        "parse_1x_s": once_s, "parse_4x_s": four_s, "parse_4x_over_1x": four_s / once_s,
    }
    print(f"{path.name}: {megabytes:.2f} MB, {data.frames} frames, {len(data)} joints, "
          f"{data.motion.shape[1]} channels (best of {REPEATS})")
    rows = [("read_bvh", parse_s, f"{megabytes / parse_s:8.1f} MB/s  "
                                  f"{data.frames / parse_s:10.0f} frames/s"),
            ("local_rotations", rotations_s, ""),
            ("world_positions (+end sites)", positions_s,
             f"{data.frames / positions_s:10.0f} frames/s"),
            ("format_bvh", write_s, ""),
            ("parse_bvh 1x motion", once_s, ""),
            ("parse_bvh 4x motion", four_s, f"ratio 4x/1x = {four_s / once_s:.2f} (linear: 4)")]
    for name, seconds, note in rows:
        print(f"  {name:30s} {seconds * 1e3:9.2f} ms  {note}")
    out = ROOT / "benchmarks" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "bvh.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out / 'bvh.json'}")


if __name__ == "__main__":
    main()
