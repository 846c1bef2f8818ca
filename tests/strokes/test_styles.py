"""Bundled stroke styles over the example character's contour and the template silhouette."""

import cv2
import numpy as np
import pytest

from sheetanim.camera import Camera
from sheetanim.errors import InputError
from sheetanim.examples.character_design import CharacterDesign
from sheetanim.examples.sheet_generator import generate_model_sheet
from sheetanim.render._renderer import FrameRenderer
from sheetanim.sheet._tracing import trace_views
from sheetanim.strokes._metrics import coverage, fidelity
from sheetanim.strokes._styles import STYLE_NAMES, bundled_style, style_strokes
from sheetanim.template import load_template


@pytest.fixture(scope="module")
def example_sheet():
    sheet = generate_model_sheet(CharacterDesign.preset("hero"), height_px=500, seed=0)
    views = trace_views(sheet.image, boxes={k: v.tolist() for k, v in sheet.views.items()})
    return sheet, views["front"].contour


@pytest.fixture(scope="module")
def template_contour():
    mesh = load_template()
    camera = Camera.framing(mesh.vertices, 0.0, 0.0, 512, 512, 0.05)
    with FrameRenderer() as renderer:
        mask = renderer.render(mesh.vertices, mesh.faces, mesh.face_bones, camera).mask
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    return max(contours, key=cv2.contourArea)[:, 0, :].astype(np.float64)


def closed(points):
    return [np.vstack([points, points[:1]])]


@pytest.mark.parametrize("name", ["long", "short", "sketchy"])
def test_generated_styles_draw_the_whole_contour(example_sheet, template_contour, name):
    for contour in (example_sheet[1], template_contour):
        style = bundled_style(name, contour, seed=3)
        strokes = [c.stroke for c in style.strokes]
        assert not style.details and len(strokes) >= 5
        assert coverage(strokes, closed(contour)) >= 0.99
        assert fidelity(strokes, closed(contour), tolerance_px=2.0 if name != "sketchy"
                        else 4.0) >= 0.97
        for stroke in strokes:
            # Pressure tapers at both ends.
            middle = stroke.pressure[len(stroke.pressure) // 2]
            assert stroke.pressure[0] < 0.6 * middle and stroke.pressure[-1] < 0.6 * middle


def test_styles_differ_as_named(example_sheet):
    contour = example_sheet[1]
    styles = {name: bundled_style(name, contour, seed=0) for name in ("long", "short",
                                                                       "sketchy")}
    length = {n: np.median([c.stroke.length for c in s.strokes]) for n, s in styles.items()}
    # Long strokes stay short enough to follow a posed body (see GENERATED_STYLES['long']).
    assert length["long"] > 2.5 * length["short"]
    assert styles["short"].average_overlap * styles["short"].spacing >= 0.2 * length["short"]
    # Sketchy: most of the outline is drawn two or more times.
    samples = len(styles["sketchy"].contour)
    passes = np.zeros(samples, int)
    for c in styles["sketchy"].strokes:
        passes[(c.segment_start + np.arange(c.segment_length)) % samples] += 1
    assert np.mean(passes >= 2) >= 0.7
    # Long strokes overlap by a small share of their length, far less than short ones.
    share = {n: styles[n].average_overlap * styles[n].spacing / length[n] for n in styles}
    assert share["long"] < 0.2 and share["long"] < 0.6 * share["short"]


def test_deterministic_with_a_seed(template_contour):
    a = style_strokes("short", template_contour, seed=5)
    b = style_strokes("short", template_contour, seed=5)
    c = style_strokes("short", template_contour, seed=6)
    assert len(a) == len(b) and all(np.array_equal(x.points, y.points) for x, y in zip(a, b,
                                                                                      strict=True))
    assert len(a) != len(c) or not all(np.array_equal(x.points, y.points)
                                       for x, y in zip(a, c, strict=True))


def test_line_art_style_from_the_sheet(example_sheet):
    sheet, contour = example_sheet
    style = bundled_style("line_art", contour, image=sheet.image)
    strokes = [c.stroke for c in style.strokes]
    # The outline's strokes are style strokes; face marks and seams are details, and the
    # side view and the labels are neither (lines of another view, not of this figure). The
    # traced contour lies on the lines' outer edge, about 3.5 px off their centres at this
    # size, hence the 5 px tolerance.
    assert len(strokes) >= 5 and len(style.details) >= 3
    x0, y0 = contour.min(axis=0) - 10
    x1, y1 = contour.max(axis=0) + 10
    for detail in style.details:
        x, y = detail.points.T
        assert np.mean((x > x0) & (x < x1) & (y > y0) & (y < y1)) >= 0.5
    assert coverage(strokes, closed(contour), tolerance_px=5.0) >= 0.9
    assert fidelity(strokes, closed(contour), tolerance_px=5.0) >= 0.9
    # Colours come from the sheet's dark ink.
    assert np.median([s.colour[:3].mean() for s in strokes]) < 0.4


def test_line_art_keeps_drawn_dots_and_drops_crumbs():
    """A felt-pen face: the outline is style, the two eye dots (short, bold, alone) and the
    mouth are details; a faint fleck of grain as short as a dot is not."""
    image = np.full((420, 320, 3), 235, np.uint8)
    cv2.ellipse(image, (160, 210), (120, 190), 0, 0, 360, (40, 30, 110), 9)
    for x in (120, 200):
        cv2.ellipse(image, (x, 150), (5, 8), 0, 0, 360, (40, 30, 110), -1)
    cv2.ellipse(image, (160, 250), (45, 25), 0, 20, 160, (40, 30, 110), 9)
    cv2.line(image, (230, 320), (234, 322), (200, 196, 190), 2)  # faint grain
    contour = trace_views(image)["front"].contour
    style = bundled_style("line_art", contour, image=image)
    centres = np.array([d.points.mean(axis=0) for d in style.details])
    for eye in ((120, 150), (200, 150)):
        assert np.linalg.norm(centres - eye, axis=1).min() < 6, centres
    assert np.linalg.norm(centres - (160, 265), axis=1).min() < 25  # the mouth
    assert np.linalg.norm(centres - (232, 321), axis=1).min() > 20  # no grain


def test_line_art_of_an_amateur_felt_pen_drawing(shared_data):
    """AnimatedDrawings char1 (felt pen): its eyes are filled dots, ~10 px of skeleton on a
    13 px line (they were dropped as crumbs before)."""
    from sheetanim.io.sheet_image import read_sheet_image

    image = read_sheet_image(shared_data / "drawings" / "animateddrawings" / "char1"
                             / "texture.png")
    contour = trace_views(image)["front"].contour
    style = bundled_style("line_art", contour, image=image)
    centres = np.array([d.points.mean(axis=0) for d in style.details])
    for eye in ((204, 121), (250, 109)):  # measured on the drawing
        assert np.linalg.norm(centres - eye, axis=1).min() < 8, eye
    # Its ~13 px outline is style, along the whole figure: the centre-line contour and the
    # outline runs allow for the width (0.36 with a pen's 8 px and 2.5 px: most of the
    # outline went to the details).
    loop = np.vstack([style.contour, style.contour[:1]])
    assert coverage([c.stroke for c in style.strokes], [loop], tolerance_px=3.0) > 0.6


def test_bad_names_and_missing_sheet(template_contour):
    with pytest.raises(InputError):
        style_strokes("crosshatch", template_contour)
    with pytest.raises(InputError):
        style_strokes("line_art", template_contour)
    assert set(STYLE_NAMES) == {"long", "short", "sketchy", "line_art"}
