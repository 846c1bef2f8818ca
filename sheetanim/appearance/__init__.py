"""The sheet's colours and drawn details carried onto every frame (SheetAnim 5.3)."""

from sheetanim.appearance._colour import (
    VertexColours,
    colour_from_sheet,
    project_vertex_colours,
    smooth_vertex_colours,
)
from sheetanim.appearance._details import (
    BoundDetails,
    bind_details,
    bind_details_to_surface,
    place_details,
    unproject,
)
from sheetanim.appearance._drawn_lines import (
    bind_drawn_lines,
    interior_lines,
    join_details,
    keep_samples,
)
from sheetanim.appearance._fidelity import (
    COLOUR_DELTA_E,
    RoundTripFidelity,
    fidelity_picture,
    palette_share,
    round_trip_fidelity,
)
from sheetanim.appearance._frame_drawings import (
    FrameDetail,
    FrameDrawings,
    FrameRedraw,
    frame_number,
)
from sheetanim.appearance._texture import fill_image, project_texture

__all__ = [
    "bind_details", "bind_details_to_surface", "BoundDetails", "colour_from_sheet",
    "FrameDetail", "FrameDrawings", "frame_number", "FrameRedraw", "place_details",
    "project_vertex_colours", "smooth_vertex_colours", "unproject", "VertexColours",
    "COLOUR_DELTA_E", "fidelity_picture", "palette_share", "round_trip_fidelity",
    "RoundTripFidelity", "fill_image", "project_texture", "bind_drawn_lines",
    "interior_lines", "join_details", "keep_samples",
]
