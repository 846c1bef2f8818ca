"""Offscreen rendering of a posed mesh into a view-depth buffer and a bone-id buffer.

This is the only module that touches OpenGL; the buffers it returns, its input checks and
its culling test live in :mod:`sheetanim.render._buffers`, its GLSL in
:mod:`sheetanim.render._shaders`. GL is loaded lazily, inside
:class:`FrameRenderer`, so ``import sheetanim`` never needs a display or EGL.

Why not pyrender's scene renderer: it always draws into a 4x multisampled framebuffer and
resolves colour linearly (ids encoded as colours blend along every edge between bones), and it
rebuilds vertex arrays per mesh change. This module makes the same headless EGL context
(:mod:`sheetanim.render._egl_context`, without importing pyrender) and draws into a
single-sample framebuffer with exact view depth (``R32F``) and the bone of the face under each
pixel (``R16I``, by ``gl_PrimitiveID``), uploading only positions
per frame. Per-vertex colours or a :class:`~sheetanim.render.SurfaceTexture` fill a third
target (``RGBA8``) in the same pass. A second program (:meth:`FrameRenderer.render_colours`,
:meth:`FrameRenderer.render_surface`) interpolates RGBA colours and writes the face under
each pixel (``R32I``) with its own vertex arrays, so alternating passes re-upload nothing.
"""

from __future__ import annotations

import ctypes
import os

import numpy as np

from sheetanim.camera import Camera
from sheetanim.errors import InputError, SheetanimError
from sheetanim.render._buffers import (
    BACKGROUND_BONE,
    BACKGROUND_FACE,
    FrameBuffers,
    check_colours,
    check_mesh,
    outward_winding,
    screen_box,
)
from sheetanim.render._gl_textures import bind_texture_units, upload_texture
from sheetanim.render._shaders import (
    COLOUR_FRAGMENT_SHADER,
    COLOUR_VERTEX_SHADER,
    FRAGMENT_SHADER,
    PAINTED_FRAGMENT_SHADER,
    PAINTED_VERTEX_SHADER,
    TEXTURED_FRAGMENT_SHADER,
    TEXTURED_VERTEX_SHADER,
    VERTEX_SHADER,
)
from sheetanim.render._texture import SurfaceTexture


class RenderUnavailableError(SheetanimError):
    """No offscreen OpenGL context could be created."""


class FrameRenderer:
    """Reusable offscreen renderer of depth + bone-id buffers.

    Holds one headless EGL context, one framebuffer per image size and one set of GPU
    buffers per mesh topology; consecutive frames of the same mesh only re-upload vertex
    positions. Use as a context manager or call :meth:`close`.

    Notes
    -----
    Set ``PYOPENGL_PLATFORM`` before anything imports OpenGL; this class sets it to ``egl``
    when unset. Software rendering (Mesa llvmpipe) works; on Debian it needs the system
    packages ``libegl1`` and ``libgl1-mesa-dri``.
    """

    def __init__(self) -> None:
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
        try:
            from OpenGL import GL

            from sheetanim.render._egl_context import EGLContext

            self._platform = EGLContext()
        except Exception as exc:  # any failure here means "no usable GL", whatever its type
            raise RenderUnavailableError(
                "could not create a headless OpenGL context "
                f"(PYOPENGL_PLATFORM={os.environ.get('PYOPENGL_PLATFORM')!r}): {exc}. "
                "Offscreen rendering needs EGL with PYOPENGL_PLATFORM=egl set before OpenGL "
                "is imported, and on Debian/Ubuntu the packages libegl1 and libgl1-mesa-dri."
            ) from exc
        self._gl = GL
        self._closed = False
        self._framebuffers: dict[tuple[int, int], tuple[int, int, int, int]] = {}
        self._mesh_key: tuple | None = None
        self._face_bones_host: np.ndarray | None = None
        self._faces_host: np.ndarray | None = None
        self._program = self._build_program()
        self._orientations: dict[tuple[int, int, int], int] = {}
        self._locations = {self._program: self._uniform_locations(self._program)}
        self._vao = GL.glGenVertexArrays(1)
        self._vbo, self._ebo, self._tbo, self._painted_cbo = GL.glGenBuffers(4)
        self._painted_program = None
        # The textured bone pass: its program, the texture it last uploaded (kept so its id
        # is not reused) with that upload's GL images and coordinate/weight buffers.
        self._textured_program = None
        self._texture: SurfaceTexture | None = None
        self._texture_images: list[int] = []
        self._texture_buffers = None
        self._painted_framebuffers: dict[tuple[int, int], tuple[int, ...]] = {}
        self._painted_cbo_vertices = 0
        self._bone_texture = GL.glGenTextures(1)
        self._vbo_bytes = 0
        self._index_count = 0
        # The colour/face-id program and its own vertex arrays (see the module docstring).
        self._colour_program = None
        self._colour_framebuffers: dict[tuple[int, int], tuple[int, int, int, int]] = {}
        self._colour_key: tuple[int, int, int] | None = None
        self._colour_vao = None
        self._colour_buffers: tuple[int, int, int] | None = None
        self._colour_index_count = 0

    # ----------------------------------------------------------------- lifetime

    def __enter__(self) -> FrameRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Free every GL object and the context. Safe to call twice."""
        if self._closed:
            return
        self._closed = True
        gl = self._gl
        self._platform.make_current()
        for fbo, colour_depth, colour_bone, depth_rb in self._framebuffers.values():
            gl.glDeleteFramebuffers(1, [fbo])
            gl.glDeleteRenderbuffers(3, [colour_depth, colour_bone, depth_rb])
        self._framebuffers.clear()
        for fbo, *renderbuffers in self._painted_framebuffers.values():
            gl.glDeleteFramebuffers(1, [fbo])
            gl.glDeleteRenderbuffers(len(renderbuffers), renderbuffers)
        self._painted_framebuffers.clear()
        if self._painted_program is not None:
            gl.glDeleteProgram(self._painted_program)
        if self._textured_program is not None:
            gl.glDeleteProgram(self._textured_program)
            gl.glDeleteBuffers(2, list(self._texture_buffers))
        if self._texture_images:
            gl.glDeleteTextures(self._texture_images)
        for fbo, colour_rb, face_rb, depth_rb in self._colour_framebuffers.values():
            gl.glDeleteFramebuffers(1, [fbo])
            gl.glDeleteRenderbuffers(3, [colour_rb, face_rb, depth_rb])
        self._colour_framebuffers.clear()
        if self._colour_program is not None:
            gl.glDeleteBuffers(3, list(self._colour_buffers))
            gl.glDeleteVertexArrays(1, [self._colour_vao])
            gl.glDeleteProgram(self._colour_program)
        gl.glDeleteTextures([self._bone_texture])
        gl.glDeleteBuffers(4, [self._vbo, self._ebo, self._tbo, self._painted_cbo])
        gl.glDeleteVertexArrays(1, [self._vao])
        gl.glDeleteProgram(self._program)
        self._platform.destroy()

    # ----------------------------------------------------------------- GL setup

    def _build_program(self, vertex_source: str = VERTEX_SHADER,
                       fragment_source: str = FRAGMENT_SHADER) -> int:
        gl = self._gl
        shaders = []
        for kind, source in ((gl.GL_VERTEX_SHADER, vertex_source),
                             (gl.GL_FRAGMENT_SHADER, fragment_source)):
            shader = gl.glCreateShader(kind)
            gl.glShaderSource(shader, source)
            gl.glCompileShader(shader)
            if not gl.glGetShaderiv(shader, gl.GL_COMPILE_STATUS):
                log = gl.glGetShaderInfoLog(shader)
                raise RenderUnavailableError(f"GL shader did not compile: {log!r}")
            shaders.append(shader)
        program = gl.glCreateProgram()
        for shader in shaders:
            gl.glAttachShader(program, shader)
        gl.glLinkProgram(program)
        if not gl.glGetProgramiv(program, gl.GL_LINK_STATUS):
            raise RenderUnavailableError(
                f"GL program did not link: {gl.glGetProgramInfoLog(program)!r}")
        for shader in shaders:
            gl.glDeleteShader(shader)
        return program

    def _away_faces(self, topology: tuple, faces: np.ndarray, vertices: np.ndarray,
                    camera: Camera):
        """GL_FRONT or GL_BACK: which winding faces away from the camera; None: draw both.

        On a closed, consistently wound mesh seen from outside, the first surface along any
        pixel's ray is a face entering the solid, so faces pointing away are never seen:
        culling them leaves every buffer as it was and halves software GL's triangle setup,
        a good part of a pass (a 1024 px frame of the example: 10.0 -> 8.2 ms). Open or
        inconsistently wound meshes, and cameras whose near plane cuts into the mesh's box,
        draw both sides.
        """
        if topology not in self._orientations:
            self._orientations[topology] = outward_winding(faces, vertices)
        winding = self._orientations[topology]
        if winding == 0:
            return None
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        if camera.view_depth(corners).min() <= camera.znear:
            return None
        gl = self._gl
        # Image rows are flipped in clip space (see _camera_uniforms), which mirrors the
        # winding: outward faces (counter-clockwise seen from outside) arrive clockwise.
        return gl.GL_FRONT if winding > 0 else gl.GL_BACK

    def _uniform_locations(self, program: int) -> tuple[int, int, int]:
        """(world_to_camera, projection, face_bones) uniform locations of a bone program."""
        gl = self._gl
        return tuple(int(gl.glGetUniformLocation(program, name))
                     for name in ("world_to_camera", "projection", "face_bones"))

    def _begin_pass(self, framebuffer: int, width: int, height: int, topology: tuple,
                    faces: np.ndarray, vertices: np.ndarray, camera: Camera) -> None:
        """Bind ``framebuffer`` with the state every pass shares.

        Exact ids, no blending, and the faces pointing away from the camera culled where that cannot
        change the image (see :meth:`_away_faces`).
        """
        gl = self._gl
        gl.glBindFramebuffer(gl.GL_FRAMEBUFFER, framebuffer)
        gl.glViewport(0, 0, width, height)
        away = self._away_faces(topology, faces, vertices, camera)
        if away is None:
            gl.glDisable(gl.GL_CULL_FACE)
        else:
            gl.glEnable(gl.GL_CULL_FACE)
            gl.glCullFace(away)
        gl.glDisable(gl.GL_BLEND)
        gl.glDisable(gl.GL_MULTISAMPLE)
        gl.glEnable(gl.GL_DEPTH_TEST)
        gl.glDepthFunc(gl.GL_LESS)

    def _camera_uniforms(self, view_location: int, projection_location: int,
                         camera: Camera) -> None:
        gl = self._gl
        # Flip clip-space y so GL's bottom-up rows read back top-down, matching image rows.
        projection = np.diag([1.0, -1.0, 1.0, 1.0]) @ camera.projection
        gl.glUniformMatrix4fv(view_location, 1, gl.GL_TRUE,
                              camera.world_to_camera.astype(np.float32))
        gl.glUniformMatrix4fv(projection_location, 1, gl.GL_TRUE, projection.astype(np.float32))

    def _build_framebuffer(self, width: int, height: int,
                           colour_formats: tuple[int, ...]) -> tuple[int, ...]:
        """A single-sample framebuffer: one render target per format plus a depth buffer.

        Returns ``(fbo, *colour renderbuffers, depth renderbuffer)``.
        """
        gl = self._gl
        fbo = gl.glGenFramebuffers(1)
        renderbuffers = [int(rb) for rb in gl.glGenRenderbuffers(len(colour_formats) + 1)]
        attachments = [gl.GL_COLOR_ATTACHMENT0 + i for i in range(len(colour_formats))]
        gl.glBindFramebuffer(gl.GL_FRAMEBUFFER, fbo)
        for rb, fmt, attach in zip(renderbuffers, (*colour_formats, gl.GL_DEPTH_COMPONENT32F),
                                   (*attachments, gl.GL_DEPTH_ATTACHMENT), strict=True):
            gl.glBindRenderbuffer(gl.GL_RENDERBUFFER, rb)
            gl.glRenderbufferStorage(gl.GL_RENDERBUFFER, fmt, width, height)
            gl.glFramebufferRenderbuffer(gl.GL_FRAMEBUFFER, attach, gl.GL_RENDERBUFFER, rb)
        gl.glDrawBuffers(len(attachments), attachments)
        status = gl.glCheckFramebufferStatus(gl.GL_FRAMEBUFFER)
        if status != gl.GL_FRAMEBUFFER_COMPLETE:
            raise RenderUnavailableError(f"GL framebuffer incomplete (status {status})")
        return (fbo, *renderbuffers)

    def _framebuffer(self, width: int, height: int, painted: bool = False) -> int:
        key = (width, height)
        gl = self._gl
        if painted:
            if key not in self._painted_framebuffers:
                self._painted_framebuffers[key] = self._build_framebuffer(
                    width, height, (gl.GL_R32F, gl.GL_R16I, gl.GL_RGBA8))
            return self._painted_framebuffers[key][0]
        if key not in self._framebuffers:
            self._framebuffers[key] = self._build_framebuffer(width, height,
                                                              (gl.GL_R32F, gl.GL_R16I))
        return self._framebuffers[key][0]

    def _bind_vertex_colours(self, colours: np.ndarray | None) -> int:
        """Attach (or detach) per-vertex colours to the bone pass; returns its program."""
        gl = self._gl
        gl.glBindVertexArray(self._vao)
        for location in (2, 3):  # the textured pass's
            gl.glDisableVertexAttribArray(location)
        if colours is None:
            gl.glDisableVertexAttribArray(1)
            return self._program
        if self._painted_program is None:
            self._painted_program = self._build_program(PAINTED_VERTEX_SHADER,
                                                        PAINTED_FRAGMENT_SHADER)
            self._locations[self._painted_program] = self._uniform_locations(
                self._painted_program)
        data = np.ascontiguousarray(colours, dtype=np.float32)
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, self._painted_cbo)
        gl.glBufferData(gl.GL_ARRAY_BUFFER, max(data.nbytes, 16), data, gl.GL_DYNAMIC_DRAW)
        gl.glEnableVertexAttribArray(1)
        gl.glVertexAttribPointer(1, 4, gl.GL_FLOAT, gl.GL_FALSE, 16, ctypes.c_void_p(0))
        return self._painted_program

    def _bind_texture(self, texture: SurfaceTexture) -> int:
        """Attach a surface texture's coordinates, weights and images to the bone pass.

        Returns its program; uploads only when the texture is another than last time.
        """
        gl = self._gl
        gl.glBindVertexArray(self._vao)
        gl.glDisableVertexAttribArray(1)
        if self._textured_program is None:
            self._textured_program = self._build_program(TEXTURED_VERTEX_SHADER,
                                                         TEXTURED_FRAGMENT_SHADER)
            program = self._textured_program
            self._locations[program] = self._uniform_locations(program)
            self._texture_buffers = tuple(int(b) for b in gl.glGenBuffers(2))
        if texture is not self._texture:
            self._upload_texture(texture)
        for location, buffer, count in ((2, self._texture_buffers[0], 4),
                                        (3, self._texture_buffers[1], 2)):
            gl.glBindBuffer(gl.GL_ARRAY_BUFFER, buffer)
            gl.glEnableVertexAttribArray(location)
            gl.glVertexAttribPointer(location, count, gl.GL_FLOAT, gl.GL_FALSE, 4 * count,
                                     ctypes.c_void_p(0))
        return self._textured_program

    def _upload_texture(self, texture: SurfaceTexture) -> None:
        self._texture_images = upload_texture(self._gl, self._texture_buffers,
                                              self._texture_images, texture)
        self._texture = texture

    def _texture_uniforms(self, program: int) -> None:
        bind_texture_units(self._gl, program, self._texture_images)

    def _upload_topology(self, faces: np.ndarray, face_bones: np.ndarray, n_vertices: int,
                         topology: tuple):
        """Upload indices and per-face bones once per mesh; reused while they do not change."""
        key = (*topology, hash(face_bones.tobytes()))
        if key == self._mesh_key:
            return
        gl = self._gl
        gl.glBindVertexArray(self._vao)
        indices = np.ascontiguousarray(faces, dtype=np.uint32)
        gl.glBindBuffer(gl.GL_ELEMENT_ARRAY_BUFFER, self._ebo)
        gl.glBufferData(gl.GL_ELEMENT_ARRAY_BUFFER, indices.nbytes, indices, gl.GL_STATIC_DRAW)
        bones = np.ascontiguousarray(face_bones, dtype=np.int16)
        if bones.size == 0:
            bones = np.zeros(1, dtype=np.int16)  # GL refuses an empty buffer texture
        gl.glBindBuffer(gl.GL_TEXTURE_BUFFER, self._tbo)
        gl.glBufferData(gl.GL_TEXTURE_BUFFER, bones.nbytes, bones, gl.GL_STATIC_DRAW)
        gl.glBindTexture(gl.GL_TEXTURE_BUFFER, self._bone_texture)
        gl.glTexBuffer(gl.GL_TEXTURE_BUFFER, gl.GL_R16I, self._tbo)
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, self._vbo)
        self._vbo_bytes = n_vertices * 12
        gl.glBufferData(gl.GL_ARRAY_BUFFER, max(self._vbo_bytes, 12), None, gl.GL_DYNAMIC_DRAW)
        gl.glEnableVertexAttribArray(0)
        gl.glVertexAttribPointer(0, 3, gl.GL_FLOAT, gl.GL_FALSE, 12, ctypes.c_void_p(0))
        self._index_count = indices.size
        self._mesh_key = key

    # ----------------------------------------------------------------- rendering

    def render(self, vertices: np.ndarray, faces: np.ndarray, face_bones: np.ndarray,
               camera: Camera, vertex_colours: np.ndarray | None = None,
               texture: SurfaceTexture | None = None) -> FrameBuffers:
        """Draw one posed mesh.

        Parameters
        ----------
        vertices : (V, 3) float64 or float32
            Posed vertex positions, world coordinates.
        faces : (T, 3) int
            Triangles as vertex indices; both sides are drawn.
        face_bones : (T,) int
            Bone (joint index) of each face, 0..32766.
        camera : Camera
            Viewpoint and image size.
        vertex_colours : (V, 4) float32, optional
            Straight RGBA per vertex in [0, 1]: also fills :attr:`FrameBuffers.colour` in
            the same pass (as :meth:`render_colours` would).
        texture : SurfaceTexture, optional
            Instead of ``vertex_colours``: :attr:`FrameBuffers.colour` sampled from its
            images per pixel, in the same pass (alpha 255 on the figure).

        Returns
        -------
        FrameBuffers
        """
        if self._closed:
            raise SheetanimError("FrameRenderer is closed")
        v, f, b = check_mesh(vertices, faces, face_bones)
        if not isinstance(camera, Camera):
            raise InputError(f"expected a Camera, got {type(camera).__name__}",
                             argument="camera")
        colours = None
        if vertex_colours is not None:
            colours = check_colours(vertex_colours, len(v))
        if texture is not None and (colours is not None or not isinstance(
                texture, SurfaceTexture) or texture.vertex_count != len(v)):
            raise InputError(f"expected a SurfaceTexture for {len(v)} vertices and no vertex "
                             f"colours beside it", argument="texture")
        painted = colours is not None or texture is not None
        gl = self._gl
        self._platform.make_current()
        width, height = camera.width, camera.height
        topology = _topology_key(f, len(v))
        self._upload_topology(f, b, len(v), topology)
        self._begin_pass(self._framebuffer(width, height, painted), width, height,
                         topology, f, v, camera)
        depth = np.full((height, width), np.inf, dtype=np.float32)
        bone_ids = np.full((height, width), BACKGROUND_BONE, dtype=np.int16)
        rgba = np.zeros((height, width, 4), dtype=np.uint8) if painted else None
        x0, y0, x1, y1 = screen_box(v, camera)
        if x1 <= x0 or y1 <= y0 or not self._index_count:
            return FrameBuffers(depth, bone_ids, rgba)
        # Software GL pays per pixel for clearing, rasterising and reading back, so all
        # three are confined to the mesh's screen box; the rest is background by definition.
        gl.glEnable(gl.GL_SCISSOR_TEST)
        gl.glScissor(x0, y0, x1 - x0, y1 - y0)
        gl.glClearBufferfv(gl.GL_COLOR, 0, np.array([np.inf, 0, 0, 0], dtype=np.float32))
        gl.glClearBufferiv(gl.GL_COLOR, 1, np.array([BACKGROUND_BONE, 0, 0, 0], dtype=np.int32))
        if painted:
            gl.glClearBufferfv(gl.GL_COLOR, 2, np.zeros(4, dtype=np.float32))
        gl.glClearBufferfv(gl.GL_DEPTH, 0, np.array([1.0], dtype=np.float32))
        program = (self._bind_texture(texture) if texture is not None
                   else self._bind_vertex_colours(colours))
        loc_view, loc_proj, loc_bones = self._locations[program]
        gl.glUseProgram(program)
        self._camera_uniforms(loc_view, loc_proj, camera)
        if texture is not None:
            self._texture_uniforms(program)
        gl.glActiveTexture(gl.GL_TEXTURE0)
        gl.glBindTexture(gl.GL_TEXTURE_BUFFER, self._bone_texture)
        gl.glUniform1i(loc_bones, 0)
        gl.glBindVertexArray(self._vao)
        self._upload_positions(self._vbo, v)
        gl.glDrawElements(gl.GL_TRIANGLES, self._index_count, gl.GL_UNSIGNED_INT,
                          ctypes.c_void_p(0))
        gl.glDisable(gl.GL_SCISSOR_TEST)
        targets = [(gl.GL_RED, gl.GL_FLOAT, depth), (gl.GL_RED_INTEGER, gl.GL_SHORT, bone_ids)]
        if rgba is not None:
            targets.append((gl.GL_RGBA, gl.GL_UNSIGNED_BYTE, rgba))
        self._read_box((x0, y0, x1, y1), targets)
        return FrameBuffers(depth, bone_ids, rgba)

    def _read_box(self, box: tuple[int, int, int, int], targets) -> None:
        """Read the bound framebuffer's colour attachments inside ``box``.

        Read colour attachment k of the bound framebuffer into ``targets[k]``'s array ``(format,
        type, array)``, only inside ``box``; ``None`` skips an attachment.
        """
        gl = self._gl
        x0, y0, x1, y1 = box
        # Straight into the full-size arrays: their rows are the image width apart.
        gl.glPixelStorei(gl.GL_PACK_ALIGNMENT, 1)
        for k, target in enumerate(targets):
            if target is None:
                continue
            fmt, kind, array = target
            gl.glPixelStorei(gl.GL_PACK_ROW_LENGTH, array.shape[1])
            gl.glReadBuffer(gl.GL_COLOR_ATTACHMENT0 + k)
            gl.glReadPixels(x0, y0, x1 - x0, y1 - y0, fmt, kind, array[y0:, x0:].ctypes.data)
        gl.glPixelStorei(gl.GL_PACK_ROW_LENGTH, 0)

    def _upload_positions(self, vbo: int, vertices: np.ndarray) -> None:
        positions = np.ascontiguousarray(vertices, dtype=np.float32)
        self._gl.glBindBuffer(self._gl.GL_ARRAY_BUFFER, vbo)
        self._gl.glBufferSubData(self._gl.GL_ARRAY_BUFFER, 0, positions.nbytes, positions)

    # ----------------------------------------------------------------- colour and face ids

    def render_colours(self, vertices: np.ndarray, faces: np.ndarray,
                       vertex_colours: np.ndarray, camera: Camera) -> np.ndarray:
        """Draw one posed mesh filled with per-vertex colours, interpolated across faces.

        Same rasterisation and depth test as :meth:`render`: the nearest surface wins and a
        pixel is covered exactly where :attr:`FrameBuffers.mask` is.

        Parameters
        ----------
        vertices : (V, 3) float64 or float32
            Posed vertex positions, world coordinates.
        faces : (T, 3) int
        vertex_colours : (V, 4) float32
            Straight RGBA per vertex in [0, 1].
        camera : Camera

        Returns
        -------
        (H, W, 4) uint8
            Straight RGBA; alpha 0 where no face covers the pixel.
        """
        colours = check_colours(vertex_colours, len(np.asarray(vertices)))
        return self._colour_pass(vertices, faces, colours, camera)[0]

    def render_face_ids(self, vertices: np.ndarray, faces: np.ndarray,
                        camera: Camera) -> np.ndarray:
        """Index of the face seen at each pixel.

        (H, W) int32: index of the face seen at each pixel, :data:`BACKGROUND_FACE` (-1) where none
        is; same depth test as :meth:`render`.
        """
        return self._colour_pass(vertices, faces, None, camera)[1]

    def _colour_pass(self, vertices, faces, colours, camera) -> tuple[np.ndarray, np.ndarray]:
        if self._closed:
            raise SheetanimError("FrameRenderer is closed")
        v, f, _ = check_mesh(vertices, faces, np.zeros(len(np.asarray(faces)), np.int64))
        if not isinstance(camera, Camera):
            raise InputError(f"expected a Camera, got {type(camera).__name__}",
                             argument="camera")
        gl = self._gl
        self._platform.make_current()
        width, height = camera.width, camera.height
        if self._colour_program is None:
            self._colour_program = self._build_program(COLOUR_VERTEX_SHADER,
                                                       COLOUR_FRAGMENT_SHADER)
            self._colour_vao = gl.glGenVertexArrays(1)
            self._colour_buffers = tuple(gl.glGenBuffers(3))
        topology = _topology_key(f, len(v))
        self._upload_colour_topology(f, len(v), topology)
        self._begin_pass(self._colour_framebuffer(width, height), width, height, topology, f,
                         v, camera)
        rgba = np.zeros((height, width, 4), dtype=np.uint8)
        face_ids = np.full((height, width), BACKGROUND_FACE, dtype=np.int32)
        x0, y0, x1, y1 = screen_box(v, camera)
        if x1 <= x0 or y1 <= y0 or not self._colour_index_count:
            return rgba, face_ids
        gl.glEnable(gl.GL_SCISSOR_TEST)
        gl.glScissor(x0, y0, x1 - x0, y1 - y0)
        gl.glClearBufferfv(gl.GL_COLOR, 0, np.zeros(4, dtype=np.float32))
        gl.glClearBufferiv(gl.GL_COLOR, 1, np.array([BACKGROUND_FACE, 0, 0, 0], dtype=np.int32))
        gl.glClearBufferfv(gl.GL_DEPTH, 0, np.array([1.0], dtype=np.float32))
        program = self._colour_program
        gl.glUseProgram(program)
        self._camera_uniforms(gl.glGetUniformLocation(program, "world_to_camera"),
                              gl.glGetUniformLocation(program, "projection"), camera)
        gl.glBindVertexArray(self._colour_vao)
        vbo, cbo, _ = self._colour_buffers
        self._upload_positions(vbo, v)
        if colours is None:
            gl.glDisableVertexAttribArray(1)
            gl.glVertexAttrib4f(1, 0.0, 0.0, 0.0, 0.0)
        else:
            gl.glEnableVertexAttribArray(1)
            data = np.ascontiguousarray(colours, dtype=np.float32)
            gl.glBindBuffer(gl.GL_ARRAY_BUFFER, cbo)
            gl.glBufferSubData(gl.GL_ARRAY_BUFFER, 0, data.nbytes, data)
        gl.glDrawElements(gl.GL_TRIANGLES, self._colour_index_count, gl.GL_UNSIGNED_INT,
                          ctypes.c_void_p(0))
        gl.glDisable(gl.GL_SCISSOR_TEST)
        self._read_box((x0, y0, x1, y1), [
            None if colours is None else (gl.GL_RGBA, gl.GL_UNSIGNED_BYTE, rgba),
            (gl.GL_RED_INTEGER, gl.GL_INT, face_ids)])
        return rgba, face_ids

    def _colour_framebuffer(self, width: int, height: int) -> int:
        key = (width, height)
        if key not in self._colour_framebuffers:
            gl = self._gl
            self._colour_framebuffers[key] = self._build_framebuffer(
                width, height, (gl.GL_RGBA8, gl.GL_R32I))
        return self._colour_framebuffers[key][0]

    def _upload_colour_topology(self, faces: np.ndarray, n_vertices: int,
                                topology: tuple) -> None:
        key = topology
        if key == self._colour_key:
            return
        gl = self._gl
        vbo, cbo, ebo = self._colour_buffers
        gl.glBindVertexArray(self._colour_vao)
        indices = np.ascontiguousarray(faces, dtype=np.uint32)
        gl.glBindBuffer(gl.GL_ELEMENT_ARRAY_BUFFER, ebo)
        gl.glBufferData(gl.GL_ELEMENT_ARRAY_BUFFER, max(indices.nbytes, 4),
                        indices if indices.size else None, gl.GL_STATIC_DRAW)
        for buffer, location, count in ((vbo, 0, 3), (cbo, 1, 4)):
            gl.glBindBuffer(gl.GL_ARRAY_BUFFER, buffer)
            gl.glBufferData(gl.GL_ARRAY_BUFFER, max(n_vertices * 4 * count, 16), None,
                            gl.GL_DYNAMIC_DRAW)
            gl.glEnableVertexAttribArray(location)
            gl.glVertexAttribPointer(location, count, gl.GL_FLOAT, gl.GL_FALSE, 4 * count,
                                     ctypes.c_void_p(0))
        self._colour_index_count = indices.size
        self._colour_key = key


def _topology_key(faces: np.ndarray, n_vertices: int) -> tuple[int, int, int]:
    """Identifies a mesh's faces (hashed once per pass; uploads and winding are cached by it)."""
    return n_vertices, len(faces), hash(np.ascontiguousarray(faces).tobytes())
