"""Tracing views on model sheets: synthetic line art with known masks, and real drawings."""

import cv2
import imageio.v3 as iio
import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.io.sheet_image import read_sheet_image
from sheetanim.sheet._tracing import ink_mask, trace_views

CHARACTERS = ("char1", "char2", "char3", "char4")


def figure_ellipses(cx: float, top: float, height: float, side: bool = False):
    """A figure as ellipses ((cx, cy), (ax, ay), angle): head, body, arms, legs."""
    h = height
    width = 0.6 if side else 1.0
    shapes = [((cx, top + 0.12 * h), (0.11 * h, 0.11 * h), 0),
              ((cx, top + 0.45 * h), (0.16 * h * width, 0.22 * h), 0)]
    if side:  # one arm hanging in front, legs one behind the other
        shapes += [((cx + 0.03 * h, top + 0.45 * h), (0.035 * h, 0.16 * h), -10),
                   ((cx - 0.02 * h, top + 0.8 * h), (0.045 * h, 0.17 * h), 0),
                   ((cx + 0.03 * h, top + 0.8 * h), (0.045 * h, 0.17 * h), 8)]
    else:
        shapes += [((cx - 0.25 * h, top + 0.33 * h), (0.14 * h, 0.035 * h), -20),
                   ((cx + 0.25 * h, top + 0.33 * h), (0.14 * h, 0.035 * h), 20),
                   ((cx - 0.08 * h, top + 0.8 * h), (0.04 * h, 0.17 * h), 0),
                   ((cx + 0.08 * h, top + 0.8 * h), (0.04 * h, 0.17 * h), 0)]
    return shapes


def draw_figure(image: np.ndarray, cx: float, top: float, height: float, *, side=False,
                ink=(20, 20, 20), fill=None, thickness=3, gap_px=0.0) -> np.ndarray:
    """Draw a line-art figure (optionally colour-filled, with a gap in the body's outline).

    Returns the true (H, W) bool mask: the shapes filled, out to the outer edge of the lines
    (every pixel their antialiased strokes touch).
    """
    truth = np.zeros(image.shape[:2], np.uint8)
    shapes = figure_ellipses(cx, top, height, side)
    for centre, axes, angle in shapes:
        c = tuple(int(round(v)) for v in centre)
        a = tuple(int(round(v)) for v in axes)
        cv2.ellipse(truth, c, a, angle, 0, 360, 255, -1)
        cv2.ellipse(truth, c, a, angle, 0, 360, 255, thickness, cv2.LINE_AA)
        if fill is not None:
            cv2.ellipse(image, c, a, angle, 0, 360, fill, -1, cv2.LINE_AA)
    for i, (centre, axes, angle) in enumerate(shapes):
        c = tuple(int(round(v)) for v in centre)
        a = tuple(int(round(v)) for v in axes)
        # The gap sits on the body's right (angle 0), clear of the limbs.
        half = np.degrees(gap_px / 2 / axes[1]) if i == 1 and gap_px else 0
        cv2.ellipse(image, c, a, angle, half, 360 - half, ink, thickness, cv2.LINE_AA)
    return truth > 0


def blank_sheet(width=640, height=480, colour=(250, 248, 244)) -> np.ndarray:
    image = np.empty((height, width, 3), np.uint8)
    image[:] = colour
    return image


def rgba(image: np.ndarray) -> np.ndarray:
    return np.concatenate([image, np.full_like(image[..., :1], 255)], axis=-1)


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / (a | b).sum())


def add_specks_and_label(image: np.ndarray, rng: np.random.Generator, label="FRONT VIEW",
                         at=(20, 460)) -> None:
    for x, y in rng.integers([0, 0], [image.shape[1], image.shape[0]], size=(25, 2)):
        cv2.circle(image, (int(x), int(y)), int(rng.integers(1, 3)), (60, 60, 60), -1)
    cv2.putText(image, label, at, cv2.FONT_HERSHEY_SIMPLEX, 0.7, (30, 30, 30), 2, cv2.LINE_AA)


@pytest.mark.parametrize("fill", [None, (90, 170, 240)], ids=["line-art", "filled"])
def test_front_view_with_a_gap_specks_and_a_label(fill):
    image = blank_sheet()
    truth = draw_figure(image, 320, 40, 380, fill=fill, gap_px=5)
    add_specks_and_label(image, np.random.default_rng(1))
    truth_after_label = truth.copy()
    views = trace_views(rgba(image), source="sheet.png")
    assert list(views) == ["front"]
    view = views["front"]
    assert iou(view.full_mask, truth_after_label) > 0.95
    assert view.source == "sheet.png" and tuple(view.image_size) == (640, 480)
    assert abs(view.height_px - 380) < 8


def test_contour_is_closed_counter_clockwise_on_screen_and_bounds_the_mask():
    image = blank_sheet()
    draw_figure(image, 320, 40, 380)
    view = trace_views(rgba(image))["front"]
    x, y = view.contour.T
    signed = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert signed < 0  # y down: negative shoelace area is counter-clockwise as seen
    steps = np.linalg.norm(np.diff(view.contour, axis=0, append=view.contour[:1]), axis=1)
    assert steps.max() < 2.0  # every boundary pixel, including the wrap-around
    assert abs(abs(signed) - view.mask.sum()) < 0.03 * view.mask.sum()
    inside = cv2.pointPolygonTest(view.contour.astype(np.float32), (320.0, 200.0), False)
    assert inside > 0


def test_front_and_side_on_one_sheet_are_split_at_the_gap():
    image = blank_sheet(900, 480)
    front = draw_figure(image, 250, 40, 380, thickness=4)
    side = draw_figure(image, 680, 40, 380, side=True, thickness=4)
    add_specks_and_label(image, np.random.default_rng(2), "SIDE", (640, 470))
    views = trace_views(rgba(image))
    assert list(views) == ["front", "side"]
    f, s = views["front"], views["side"]
    assert f.box[0] == 0 and f.box[2] == s.box[0] and s.box[2] == 900
    assert 250 + 0.39 * 380 < f.box[2] < 680 - 0.2 * 380
    assert iou(f.full_mask, front) > 0.95 and iou(s.full_mask, side) > 0.95
    assert np.all(s.contour[:, 0] >= s.box[0])
    # Naming the views changes which is which; boxes override the split.
    swapped = trace_views(rgba(image), views=("side", "front"))
    assert iou(swapped["side"].full_mask, front) > 0.95
    boxed = trace_views(rgba(image), boxes={"front": (100, 0, 420, 480),
                                            "side": (560, 20, 800, 480)})
    assert tuple(boxed["side"].box) == (560, 20, 800, 480)
    assert iou(boxed["side"].full_mask, side) > 0.95


def test_two_images_one_view_each():
    front_image, side_image = blank_sheet(), blank_sheet(400, 480)
    draw_figure(front_image, 320, 40, 380)
    side = draw_figure(side_image, 200, 40, 380, side=True)
    side_view = trace_views(rgba(side_image), views=("side",), source="side.png")
    assert list(side_view) == ["side"] and side_view["side"].source == "side.png"
    assert iou(side_view["side"].full_mask, side) > 0.95


def test_transparent_background_and_jpeg():
    image = blank_sheet()
    truth = draw_figure(image, 320, 40, 380, fill=(200, 120, 60))
    alpha = np.where(truth | (image.min(axis=2) < 200), 255, 0).astype(np.uint8)
    cutout = np.dstack([np.where(alpha[..., None] > 0, image, 0), alpha])  # black under alpha 0
    assert iou(trace_views(cutout)["front"].full_mask, truth) > 0.95
    ok, jpeg = cv2.imencode(".jpg", image[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 70])
    decoded = cv2.imdecode(jpeg, cv2.IMREAD_COLOR)[..., ::-1]
    assert ok and iou(trace_views(rgba(np.ascontiguousarray(decoded)))["front"].full_mask,
                      truth) > 0.95


def test_grey_and_rgb_arrays_are_accepted():
    image = blank_sheet()
    truth = draw_figure(image, 320, 40, 380)
    assert iou(trace_views(image)["front"].full_mask, truth) > 0.95
    assert iou(trace_views(image.min(axis=2))["front"].full_mask, truth) > 0.95


def test_ink_ignores_uneven_lighting_and_transparent_pixels():
    ramp = np.linspace(150, 250, 640)[None, :, None]  # a page lit from one side
    image = np.broadcast_to(ramp, (480, 640, 3)).astype(np.uint8).copy()
    cv2.line(image, (60, 100), (580, 100), (40, 40, 40), 3)
    ink = ink_mask(rgba(image))
    assert ink[99:102, 70:570].all() and ink.sum() < 1.5 * 5 * 520
    cutout = np.zeros((480, 640, 4), np.uint8)  # black, but transparent: background
    cutout[..., 3] = 100
    cv2.line(cutout, (60, 300), (580, 300), (0, 0, 0, 255), 3)
    ink = ink_mask(cutout)
    assert ink[299:302, 70:570].all() and ink.sum() < 1.5 * 5 * 520


def test_blank_sheet_is_refused():
    image = blank_sheet()
    rng = np.random.default_rng(3)
    noisy = np.clip(image + rng.normal(0, 2, image.shape), 0, 255).astype(np.uint8)
    for sheet in (image, noisy):
        with pytest.raises(InputError, match="nothing drawn") as err:
            trace_views(rgba(sheet), source="blank.png")
        assert "blank.png" in str(err.value)


def test_two_characters_in_one_view_are_refused():
    image = blank_sheet(900, 480)
    draw_figure(image, 250, 40, 380)
    draw_figure(image, 650, 40, 380)
    with pytest.raises(InputError, match="two characters in one view"):
        trace_views(rgba(image), views=("front",), source="two.png")
    with pytest.raises(InputError, match="2 characters in the front view"):
        trace_views(rgba(image), boxes={"front": (0, 0, 900, 480)})


def test_more_than_two_figures_are_refused():
    image = blank_sheet(1200, 480)
    for cx in (200, 600, 1000):
        draw_figure(image, cx, 40, 380)
    with pytest.raises(InputError, match="found 3 figures"):
        trace_views(rgba(image), source="crowd.png")


def test_open_line_art_is_refused():
    image = blank_sheet()
    cv2.ellipse(image, (320, 240), (200, 180), 0, 200, 340, (0, 0, 0), 4, cv2.LINE_AA)
    with pytest.raises(InputError, match="no closed outline") as err:
        trace_views(rgba(image), source="arc.png")
    assert "arc.png" in str(err.value)


def test_bad_boxes_and_views_are_refused():
    image = rgba(blank_sheet())
    with pytest.raises(InputError, match="inside the 640x480 image"):
        trace_views(image, boxes={"front": (0, 0, 700, 480)})
    with pytest.raises(InputError, match="a box for each"):
        trace_views(image, boxes={"front": (0, 0, 100, 100)}, views=("front", "side"))
    with pytest.raises(InputError, match="expected views"):
        trace_views(image, views=("back",))


@pytest.fixture(scope="module")
def drawings(shared_data):
    return shared_data / "drawings" / "animateddrawings"


@pytest.mark.parametrize("name", CHARACTERS)
def test_real_drawings_match_their_masks(drawings, name):
    texture = read_sheet_image(drawings / name / "texture.png")
    truth = iio.imread(drawings / name / "mask.png") > 127
    views = trace_views(texture, source=str(drawings / name / "texture.png"))
    assert list(views) == ["front"]
    score = iou(views["front"].full_mask, truth)
    print(f"{name}: IoU {score:.4f}")
    assert score >= 0.95
