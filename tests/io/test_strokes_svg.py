"""SVG stroke reader: path commands, shapes, transforms, styles, and refusing bad files."""

import numpy as np
import pytest

from sheetanim.errors import InputError
from sheetanim.io.strokes_svg import parse_strokes_svg, read_strokes_svg

HEAD = '<svg xmlns="http://www.w3.org/2000/svg" width="400" height="300" viewBox="0 0 400 300">'


def svg(body: str, head: str = HEAD) -> bytes:
    return f'<?xml version="1.0"?>\n{head}{body}</svg>'.encode()


def one(body: str):
    result = parse_strokes_svg(svg(body))
    assert len(result.strokes) == 1, result.warnings
    return result.strokes[0]


def test_lines_absolute_and_relative():
    stroke = one('<path d="M10,10 L20 10 h10 v10 l-5 5 H0 V0" stroke="#000"/>')
    np.testing.assert_allclose(stroke.points, [[10, 10], [20, 10], [30, 10], [30, 20],
                                               [25, 25], [0, 25], [0, 0]])
    stroke = one('<path d="m10 10 20 0 0 20z" stroke="#000"/>')
    np.testing.assert_allclose(stroke.points, [[10, 10], [30, 10], [30, 30], [10, 10]])


def test_cubic_and_smooth_curves_are_flattened_on_the_curve():
    stroke = one('<path d="M0 0 C0 50 100 50 100 0 S200 -50 200 0" stroke="black"/>')
    assert len(stroke.points) > 50
    np.testing.assert_allclose(stroke.points[[0, -1]], [[0, 0], [200, 0]])
    # Midpoint of the first cubic: (50, 37.5); of the reflected second: (150, -37.5).
    d = np.linalg.norm(stroke.points - [50, 37.5], axis=1).min()
    assert d < 1.0
    assert np.linalg.norm(stroke.points - [150, -37.5], axis=1).min() < 1.0
    steps = np.linalg.norm(np.diff(stroke.points, axis=0), axis=1)
    assert steps.max() <= 1.5


def test_quadratic_and_smooth_quadratic_relative():
    stroke = one('<path d="m0 0 q50 100 100 0 t100 0" stroke="black"/>')
    np.testing.assert_allclose(stroke.points[-1], [200, 0], atol=1e-9)
    assert np.linalg.norm(stroke.points - [50, 50], axis=1).min() < 1.0
    assert np.linalg.norm(stroke.points - [150, -50], axis=1).min() < 1.0


def test_arcs_lie_on_their_circle():
    # The large arc round (100, 100) from angle 0 to just past it runs the negative way.
    stroke = one('<path d="M150 100 A50 50 0 1 0 150 100.01" stroke="black"/>')
    radius = np.linalg.norm(stroke.points - [100, 100], axis=1)
    np.testing.assert_allclose(radius, 50, atol=0.05)
    assert stroke.length == pytest.approx(2 * np.pi * 50, rel=0.01)
    assert stroke.points[len(stroke.points) // 4, 1] < 100  # up first (y down)
    # The positive sweep takes the other circle through the two points.
    stroke = one('<path d="M150 100 A50 50 0 1 1 150 100.01" stroke="black"/>')
    assert stroke.points[:, 0].max() == pytest.approx(250, abs=0.1)
    # A half circle with relative end point and a too-small radius (scaled up per spec).
    stroke = one('<path d="M0 0 a10 10 0 0 1 40 0" stroke="black"/>')
    np.testing.assert_allclose(np.linalg.norm(stroke.points - [20, 0], axis=1), 20,
                               atol=0.05)


def test_shapes():
    result = parse_strokes_svg(svg(
        '<g stroke="black"><polyline points="0,0 10,0 10,10"/><polygon points="0 0 5 0 5 5"/>'
        '<line x1="1" y1="2" x2="3" y2="4"/><rect x="10" y="10" width="20" height="5"/>'
        '<circle cx="50" cy="50" r="10"/><ellipse cx="0" cy="0" rx="5" ry="2"/></g>'))
    assert len(result.strokes) == 6
    np.testing.assert_allclose(result.strokes[1].points[-1], [0, 0])
    np.testing.assert_allclose(result.strokes[2].points, [[1, 2], [3, 4]])
    assert result.strokes[3].length == pytest.approx(50)
    assert result.strokes[4].length == pytest.approx(2 * np.pi * 10, rel=0.01)


def test_group_transforms_compose_and_scale_width():
    stroke = one('<g transform="translate(100 50) scale(2)"><g transform="matrix(1 0 0 1 5 0)">'
                 '<path d="M0 0 L10 0" stroke="black" stroke-width="3"/></g></g>')
    np.testing.assert_allclose(stroke.points, [[110, 50], [130, 50]])
    assert stroke.width == pytest.approx(6)
    stroke = one('<path transform="rotate(90)" d="M0 0 L10 0" stroke="black"/>')
    np.testing.assert_allclose(stroke.points, [[0, 0], [0, 10]], atol=1e-12)


def test_colours_widths_and_inheritance():
    result = parse_strokes_svg(svg(
        '<g style="stroke:#ff0000;stroke-width:4px" opacity="0.5">'
        '<path d="M0 0 L1 1" stroke-opacity="0.5"/>'
        '<path d="M0 0 L1 1" style="stroke:rgb(0, 255, 0)"/>'
        '<path d="M0 0 L1 1" stroke="#00f" stroke-width="1mm"/></g>'))
    red, green, blue = result.strokes
    np.testing.assert_allclose(red.colour, [1, 0, 0, 0.25])
    assert red.width == pytest.approx(4)
    np.testing.assert_allclose(green.colour, [0, 1, 0, 0.5])
    np.testing.assert_allclose(blue.colour[:3], [0, 0, 1])
    assert blue.width == pytest.approx(96 / 25.4)
    assert result.view_box.tolist() == [0, 0, 400, 300]
    assert result.size.tolist() == [400, 300]


def test_subpaths_are_separate_strokes():
    result = parse_strokes_svg(svg('<path d="M0 0 L10 0 M20 0 L30 0 Z l5 5" stroke="k"/>'))
    assert len(result.strokes) == 3
    assert any("colour" in w for w in result.warnings)


def test_unsupported_and_broken_elements_are_skipped_with_warnings():
    result = parse_strokes_svg(svg(
        '<defs><path id="hidden" d="M0 0 L5 5" stroke="black"/></defs>'
        '<text x="0" y="0">label</text><image href="sheet.png" width="10" height="10"/>'
        '<path id="nan" d="M0 0 L nan 5" stroke="black"/>'
        '<path id="dot" d="M5 5" stroke="black"/>'
        '<path id="zero" d="M5 5 L5 5" stroke="black"/>'
        '<path id="filled" d="M0 0 L5 5 L0 5 z" fill="red"/>'
        '<path id="nostroke" d="M0 0 L5 5" stroke="none"/>'
        '<path id="badtransform" transform="wobble(3)" d="M0 0 L5 5" stroke="black"/>'
        '<path id="short" d="M0 0 C 1 2" stroke="black"/>'
        '<path id="ok" d="M0 0 L5 5" stroke="black"/>'))
    assert len(result.strokes) == 1
    text = "\n".join(result.warnings)
    for needle in ("<text>", "<image>", "'nan'", "'dot'", "'zero'", "'filled'", "'nostroke'",
                   "'badtransform'", "'short'"):
        assert needle in text
    assert "hidden" not in text


@pytest.mark.parametrize("data, needle", [
    (b"", "empty"),
    (b"   \n", "empty"),
    (b"not xml", "well-formed"),
    (b"<html/>", "<svg>"),
    (svg(""), "no stroke"),
    (svg('<text>hi</text><path d="M1 1" stroke="black"/>'), "no stroke"),
    (b'<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;">]>'
     b'<svg xmlns="http://www.w3.org/2000/svg"><desc>&b;</desc></svg>', "unsafe"),
    (b'<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
     b'<svg xmlns="http://www.w3.org/2000/svg"><desc>&x;</desc></svg>', "unsafe"),
])
def test_bad_files_raise_input_error(data, needle):
    with pytest.raises(InputError, match=needle):
        parse_strokes_svg(data, source="drawn.svg")


def test_read_from_file(tmp_path):
    path = tmp_path / "strokes.svg"
    path.write_bytes(svg('<path d="M0 0 L3 4" stroke="black"/>'))
    assert read_strokes_svg(path).strokes[0].length == pytest.approx(5)
    with pytest.raises(InputError, match="cannot read"):
        read_strokes_svg(tmp_path / "missing.svg")


def test_inkscape_namespaces_and_doctype_are_accepted():
    data = (b'<?xml version="1.0"?><!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN" '
            b'"http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd">'
            b'<svg xmlns="http://www.w3.org/2000/svg" '
            b'xmlns:sodipodi="http://sodipodi.sourceforge.net/DTD/sodipodi-0.dtd" '
            b'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape">'
            b'<sodipodi:namedview inkscape:zoom="1"/><metadata/>'
            b'<g inkscape:groupmode="layer" inkscape:label="Strokes">'
            b'<path d="m 10,10 c 5,0 10,5 10,10" style="fill:none;stroke:#1a1a1a;'
            b'stroke-width:2.5" inkscape:connector-curvature="0"/></g></svg>')
    result = parse_strokes_svg(data)
    assert len(result.strokes) == 1 and not result.warnings
    np.testing.assert_allclose(result.strokes[0].points[-1], [20, 20])
    assert result.strokes[0].width == pytest.approx(2.5)


@pytest.mark.parametrize("body", ['<path d="m 20 150 a 1e308 25 0 1 0 50 0"/>',
                                  '<path d="M 1 1 C 1 1 1e308 3 4 4"/>',
                                  '<circle cx="3" cy="5" r="1e308"/>',
                                  '<polyline points="1,1 1e200,3"/>',
                                  '<g transform="rotate(1e400)"><path d="M 1 1 L 5 5"/></g>'])
def test_numbers_beyond_1e7_skip_their_element_with_a_warning(body):
    # 1e308 in path data overflowed (OverflowError) where the curve was flattened.
    result = parse_strokes_svg(svg(body + '<path d="M 0 0 L 9 9"/>'))
    assert len(result.strokes) == 1 and len(result.warnings) == 1


def test_a_subnormal_arc_radius_is_a_straight_line():
    # 1e-320 made the arc's centre NaN (ValueError when counting its chords).
    stroke = one('<path d="M 20 150 a 1e-320 25 0 1 0 50 0"/>')
    assert np.allclose(stroke.points, [[20, 150], [70, 150]])


@pytest.mark.parametrize("encoding", ["UTF0x10", "rot13", "utf-16", "latin-1", "punycode"])
def test_an_encoding_other_than_utf8_is_refused_in_one_line(encoding):
    # Python's XML parser looked the name up as a codec: LookupError, ValueError, UnicodeError.
    doc = svg('<path d="M 0 0 L 9 9"/>').replace(b'version="1.0"',
                                                 f'version="1.0" encoding="{encoding}"'.encode())
    with pytest.raises(InputError, match=f"encoding '{encoding}'; expected UTF-8"):
        parse_strokes_svg(doc)


def test_bytes_that_are_not_utf8_are_refused_with_their_line_and_a_bom_is_read():
    doc = svg('\n<path d="M 0 0 L 9 9" stroke="#000"/><desc>caf\xe9</desc>')
    with pytest.raises(InputError, match="expected UTF-8") as info:
        parse_strokes_svg(doc.replace("é".encode(), b"\xe9"))
    assert info.value.line == 3
    assert len(parse_strokes_svg(b"\xef\xbb\xbf" + doc).strokes) == 1
