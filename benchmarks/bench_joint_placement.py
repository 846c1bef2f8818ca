"""Automatic joint placement against true joints, on every humanoid sheet at hand.

Run from the repository root: ``.venv/bin/python benchmarks/bench_joint_placement.py``.
Places the joints of each view with :func:`sheetanim.sheet.place_joints` (nothing known; a
side view with its sheet's front view, as ``sheetanim init`` does) and
measures each required joint's distance from the truth as a share of the figure's height: the
3D characters' renders of ``../shared/data/characters3d`` (front and side; a side-view elbow
or wrist foreshortened to a point, the T-pose arm seen end on, is not measured), AnimatedDrawings
char1-4 against their ``char_cfg.yaml`` and the bundled example. The issue's goal, front views:
mean <= 3%, worst joint <= 8%. Prints a table, writes ``benchmarks/results/joint_placement.json``
and one overlay per view in ``benchmarks/results/joint_placement/`` (truth green, placed red,
joints placed unsure of ringed blue). With ``--register`` each sheet is then registered on its
automatic joints (:func:`sheetanim.registration.register_sheet`), adding the IoU per view and
the registration's seconds.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
DATA = Path(os.environ.get("SHEETANIM_SHARED_DATA", ROOT.parent / "shared" / "data"))
OUT = ROOT / "benchmarks" / "results"

from sheetanim.sheet import place_joints, unsure_joints  # noqa: E402
from tests.joint_truth import TruthCase, example_cases, shared_cases  # noqa: E402

GOAL_MEAN, GOAL_WORST = 0.03, 0.08


def _overlay(case: TruthCase, placed, path: Path) -> None:
    """The view's mask in grey, true joints green, placed red (ringed blue where unsure)."""
    x0, y0, _x1, _y1 = (int(v) for v in case.view.box)
    img = np.where(case.view.mask[..., None], 200, 255).astype(np.uint8).repeat(3, axis=2)
    scale = 600.0 / max(img.shape[0], 1)
    img = cv2.resize(img, (max(1, round(img.shape[1] * scale)), 600),
                     interpolation=cv2.INTER_NEAREST)
    unsure = set(unsure_joints(placed))

    def px(p):
        return tuple(int(round(v)) for v in (np.asarray(p) - (x0, y0)) * scale)

    for name in case.evaluated:
        t, p = case.truth.get(name), placed.get(name)
        cv2.line(img, px(t), px(p), (0, 0, 0), 1, cv2.LINE_AA)
        cv2.circle(img, px(t), 4, (0, 160, 0), -1, cv2.LINE_AA)
        cv2.circle(img, px(p), 4, (0, 0, 220), -1, cv2.LINE_AA)
        if name in unsure:
            cv2.circle(img, px(p), 9, (220, 0, 0), 1, cv2.LINE_AA)
    cv2.imwrite(str(path), img)


def _register(rows: list[dict], placed_by_sheet: dict) -> None:
    """Register every sheet on its automatic joints; its IoU per view into ``rows``."""
    from sheetanim.errors import InputError
    from sheetanim.registration import register_sheet
    from sheetanim.render import FrameRenderer

    with FrameRenderer() as renderer:
        for sheet, placed in placed_by_sheet.items():
            views = {name: view for name, (view, _) in placed.items()}
            joints = {name: joints for name, (_, joints) in placed.items()}
            try:
                reg = register_sheet(views, joints, renderer=renderer)
            except InputError as exc:
                print(f"{sheet}: not registered: {exc}")
                continue
            for row in rows:
                if row["sheet"] == sheet and row["view"] in reg.iou:
                    row.update(iou=float(reg.iou[row["view"]]), register_s=reg.seconds)


def main() -> None:
    """Place, measure, print the table, write the results and overlays."""
    cases = shared_cases(DATA) + example_cases(ROOT)
    pictures = OUT / "joint_placement"
    pictures.mkdir(parents=True, exist_ok=True)
    place_joints(cases[0].view)   # warm-up (imports, numba)
    rows, fronts, placed_by_sheet = [], {}, {}
    for case in cases:
        # As sheetanim init does: the front first, the side view with the front's joints.
        t0 = time.perf_counter()
        placed = place_joints(case.view, front=fronts.get(case.sheet))
        seconds = time.perf_counter() - t0
        if case.view.name == "front":
            fronts[case.sheet] = placed
        placed_by_sheet.setdefault(case.sheet, {})[case.view.name] = (case.view, placed)
        errors = case.errors(placed)
        worst = max(errors, key=errors.get)
        rows.append({"sheet": case.sheet, "view": case.view.name,
                     "height_px": case.view.height_px,
                     "mean": float(np.mean(list(errors.values()))), "worst": errors[worst],
                     "worst_joint": worst, "seconds": seconds,
                     "errors": {k: round(v, 4) for k, v in errors.items()}})
        stem = f"{case.sheet.split()[0]}_{case.view.name}"
        _overlay(case, placed, pictures / f"{stem}.png")
    if "--register" in sys.argv[1:]:
        _register(rows, placed_by_sheet)
    print("automatic joint placement: error as a share of the figure's height")
    print(f"{'sheet':18s} {'view':5s} {'px':>5s} {'mean':>6s} {'worst':>6s} "
          f"{'worst joint':15s} {'s':>5s}  goal")
    for r in rows:
        ok = r["mean"] <= GOAL_MEAN and r["worst"] <= GOAL_WORST
        iou = f"  IoU {r['iou']:.3f} ({r['register_s']:.1f} s)" if "iou" in r else ""
        print(f"{r['sheet']:18s} {r['view']:5s} {r['height_px']:5.0f} {100 * r['mean']:5.1f}% "
              f"{100 * r['worst']:5.1f}% {r['worst_joint']:15s} {r['seconds']:5.2f}  "
              f"{'ok' if ok else 'MISSED'}{iou}")
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "joint_placement.json").write_text(json.dumps(
        {"goal": {"mean": GOAL_MEAN, "worst": GOAL_WORST}, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
