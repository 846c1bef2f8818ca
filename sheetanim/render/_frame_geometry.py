"""Per-frame geometry of a posed mesh: skinned vertices, depth and bone-id buffers, bone curves.

SheetAnim section 5.1 for a whole motion, as a stream. Rendering must stay on the thread that
owns the GL context, but curve extraction is numpy and OpenCV work that releases the GIL for
most of its time, so frame ``i``'s curves are traced on a worker thread while frame ``i + 1``
renders. Frames come out in order and are identical to tracing them one by one.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from sheetanim.blas_threads import one_blas_thread
from sheetanim.camera import Camera
from sheetanim.errors import InputError, SheetanimError
from sheetanim.motion import Motion
from sheetanim.render._bone_curves import FrameCurves, extract_bone_curves
from sheetanim.render._renderer import FrameBuffers, FrameRenderer
from sheetanim.render._skinning import skin
from sheetanim.render._texture import SurfaceTexture
from sheetanim.rigged_mesh import RiggedMesh


@dataclass(frozen=True, eq=False)
class FrameGeometry:
    """What one frame of a motion looks like from its camera.

    Parameters
    ----------
    frame : int
        Frame index in the motion.
    camera : Camera
    vertices : (V, 3) float64
        Posed mesh vertices, world coordinates.
    buffers : FrameBuffers
        Depth and bone ids, image-sized.
    curves : FrameCurves
        Per-bone silhouette and occluding-contour curves.
    """

    frame: int
    camera: Camera
    vertices: np.ndarray
    buffers: FrameBuffers
    curves: FrameCurves


class FrameCancelled(SheetanimError):
    """A frame stopped because its ``cancelled`` callback said so.

    (:func:`iter_frame_geometry`, :func:`sheetanim.animation.iter_animation_frames`).
    """


def stop_if_cancelled(cancelled: Callable[[], bool] | None, what: str = "the frame") -> None:
    """Raise :class:`FrameCancelled` when ``cancelled`` is given and says so."""
    if cancelled is not None and cancelled():
        raise FrameCancelled(f"{what} was cancelled")


def iter_frame_geometry(
    mesh: RiggedMesh,
    motion: Motion,
    camera: Camera | Callable[[int, np.ndarray], Camera],
    *,
    frames: Iterable[int] | None = None,
    renderer: FrameRenderer | None = None,
    pipelined: bool = True,
    batch: int = 32,
    vertex_colours: np.ndarray | None = None,
    texture: SurfaceTexture | None = None,
    cancelled: Callable[[], bool] | None = None,
    **curve_options,
) -> Iterator[FrameGeometry]:
    """Skin, render and trace frames of ``motion`` one after another.

    Parameters
    ----------
    mesh : RiggedMesh
        Mesh on the motion's skeleton.
    motion : Motion
    camera : Camera or callable
        One camera for every frame, or ``camera(frame, vertices) -> Camera`` for a moving one.
    frames : iterable of int, optional
        Frame indices, default all.
    renderer : FrameRenderer, optional
        Reused when given (and left open); otherwise one is made and closed.
    pipelined : bool
        Trace curves on a worker thread while the next frame renders.
    batch : int
        Frames skinned together (one vectorised call) ahead of rendering.
    vertex_colours : (V, 4) float32, optional
        Straight RGBA per vertex: each frame's ``buffers.colour`` is filled in the same
        render pass (see :meth:`~sheetanim.render.FrameRenderer.render`).
    texture : SurfaceTexture, optional
        Instead of ``vertex_colours``: ``buffers.colour`` sampled from it per pixel, in the
        same pass.
    cancelled : callable, optional
        Asked between a frame's render and its curve tracing (not pipelined): True raises
        :class:`FrameCancelled`, so an interactive preview drops a frame nobody waits for
        without tracing it.
    **curve_options
        Passed to :func:`~sheetanim.render.extract_bone_curves` (``parents`` defaults to
        the mesh's skeleton's).

    Yields
    ------
    FrameGeometry
        In the order of ``frames``.
    """
    if len(mesh.skeleton) != len(motion.skeleton):
        raise InputError("the mesh and the motion must share one skeleton", argument="motion")
    picks = np.arange(motion.frames) if frames is None else np.asarray(list(frames), np.int64)
    if picks.size and (picks.min() < 0 or picks.max() >= motion.frames):
        raise InputError(f"frames must lie in 0..{motion.frames - 1}", argument="frames")
    # Parts that never join along the surface draw their line however close they pass.
    curve_options.setdefault("parents", mesh.skeleton.parents)
    own = renderer is None
    renderer = FrameRenderer() if own else renderer
    if pipelined:
        one_blas_thread()  # the curve thread and this one both multiply large arrays
    pool = ThreadPoolExecutor(max_workers=1) if pipelined else None
    pending: tuple[int, Camera, np.ndarray, FrameBuffers, Future | FrameCurves] | None = None
    try:
        for start in range(0, len(picks), max(1, batch)):
            chunk = picks[start:start + batch]
            verts = skin(mesh, motion.rotations[chunk], motion.root_positions[chunk])
            for frame, v in zip(chunk, verts, strict=True):
                cam = camera(int(frame), v) if callable(camera) else camera
                buffers = renderer.render(v, mesh.faces, mesh.face_bones, cam,
                                          vertex_colours=vertex_colours, texture=texture)
                if pool is None:
                    stop_if_cancelled(cancelled, f"frame {int(frame)}")
                traced = (pool.submit(extract_bone_curves, buffers, **curve_options) if pool
                          else extract_bone_curves(buffers, **curve_options))
                if pending is not None:
                    yield _finish(pending)
                pending = (int(frame), cam, v, buffers, traced)
        if pending is not None:
            yield _finish(pending)
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
        if own:
            renderer.close()


def frame_geometry(
    mesh: RiggedMesh,
    motion: Motion,
    frame: int,
    camera: Camera | Callable[[int, np.ndarray], Camera],
    *,
    renderer: FrameRenderer | None = None,
    **curve_options,
) -> FrameGeometry:
    """Skin, render and trace one frame of ``motion`` (:func:`iter_frame_geometry`'s step).

    Parameters
    ----------
    mesh : RiggedMesh
        Mesh on the motion's skeleton.
    motion : Motion
    frame : int
        Frame index, ``0 <= frame < motion.frames``.
    camera : Camera or callable
        The camera, or ``camera(frame, vertices) -> Camera`` given the posed vertices.
    renderer : FrameRenderer, optional
        Reused when given (and left open); otherwise one is made and closed.
    **curve_options
        Passed to :func:`~sheetanim.render.extract_bone_curves`.

    Returns
    -------
    FrameGeometry
    """
    if not 0 <= frame < motion.frames:
        raise InputError(f"frame {frame} is outside 0..{motion.frames - 1}", argument="frame")
    return next(iter_frame_geometry(mesh, motion, camera, frames=(frame,), renderer=renderer,
                                    pipelined=False, **curve_options))


def _finish(pending) -> FrameGeometry:
    frame, cam, v, buffers, traced = pending
    curves = traced.result() if isinstance(traced, Future) else traced
    return FrameGeometry(frame, cam, v, buffers, curves)
