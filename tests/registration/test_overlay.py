"""Registration overlays: the registered mesh's outline in each view."""

import cv2
import numpy as np

from sheetanim.examples import generate_model_sheet
from sheetanim.examples.character_design import CharacterDesign
from sheetanim.registration import register_sheet, registered_outlines, render_silhouette
from sheetanim.sheet import trace_views


def test_registered_outlines_trace_the_rendered_silhouette_of_each_view(renderer):
    sheet = generate_model_sheet(CharacterDesign.preset("chibi"), height_px=400,
                                 renderer=renderer)
    views = trace_views(sheet.image)
    reg = register_sheet(views, sheet.joints, renderer=renderer)
    record = reg.to_record()
    outlines = registered_outlines(reg.mesh, record, renderer)
    assert sorted(outlines) == ["front", "side"]
    for name, lines in outlines.items():
        mask = render_silhouette(reg.mesh, reg.poses[name], renderer)
        assert lines and all(p.ndim == 2 and p.shape[1] == 2 and len(p) >= 3 for p in lines)
        # Filled back in, the outlines give the silhouette (they run through boundary pixel
        # centres, so filling the polygons covers the boundary pixels).
        filled = np.zeros(mask.shape, np.uint8)
        cv2.fillPoly(filled, [np.round(p - 0.5).astype(np.int32) for p in lines], 1)
        iou = (filled.astype(bool) & mask).sum() / (filled.astype(bool) | mask).sum()
        assert iou > 0.98, (name, iou)
    assert list(registered_outlines(reg.mesh, record, renderer, views=["side"])) == ["side"]
    front_only = {**record, "poses": {"front": record["poses"]["front"]}}
    assert list(registered_outlines(reg.mesh, front_only, renderer, views)) == ["front"]
