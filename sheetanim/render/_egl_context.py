"""A headless OpenGL 4.1 core context through EGL (no window, no surface).

The context pyrender's ``EGLPlatform`` makes (the same plugin, device, configuration and
context attributes), made with PyOpenGL's EGL bindings directly: importing
``pyrender.platforms.egl`` runs pyrender's package, which loads its viewer (pyglet), trimesh
and networkx, 0.3-0.6 s of every render's and every worker's start on this machine, for a
dozen EGL calls.
"""

from __future__ import annotations

import ctypes
import os

EGL_PLATFORM_DEVICE_EXT = 0x313F
"""EGL_EXT_platform_device's platform (not in PyOpenGL's constants)."""


def _egl():
    """PyOpenGL's EGL module, with the EGL platform plugin installed (as pyrender does).

    Installing it makes OpenGL's GL functions resolve through EGL even where something imported
    OpenGL for another platform first.
    """
    import OpenGL.platform

    plugin = OpenGL.platform.PlatformPlugin.by_name("egl")
    if plugin is None:
        raise RuntimeError("PyOpenGL has no EGL platform plugin")
    plugin_class = plugin.load()
    plugin.loaded = True
    plugin_class().install(vars(OpenGL.platform))
    from OpenGL import EGL

    return EGL


def _extension(egl, name: str, result, *arguments):
    """An EGL extension function by name, None where the driver has none."""
    address = egl.eglGetProcAddress(name)
    if address is None:
        return None
    prototype = ctypes.CFUNCTYPE(result)
    prototype.argtypes = arguments
    return prototype(address)


def _display(egl):
    """The first EGL device's display (EGL_EXT_device_enumeration), else the default one."""
    from OpenGL._opaque import opaque_pointer_cls

    query = _extension(egl, "eglQueryDevicesEXT", egl.EGLBoolean)
    platform_display = _extension(egl, "eglGetPlatformDisplayEXT", egl.EGLDisplay)
    if query is not None and platform_display is not None:
        devices = (opaque_pointer_cls("EGLDeviceEXT") * 1)()
        count = egl.EGLint()
        if query(1, devices, ctypes.pointer(count)) and count.value >= 1:
            return platform_display(EGL_PLATFORM_DEVICE_EXT, devices[0], None)
    # The default display would follow an X server's DISPLAY: headless means without it.
    x_display = os.environ.pop("DISPLAY", None)
    try:
        return egl.eglGetDisplay(egl.EGL_DEFAULT_DISPLAY)
    finally:
        if x_display is not None:
            os.environ["DISPLAY"] = x_display


class EGLContext:
    """An OpenGL 4.1 core profile context on an EGL display, current once made.

    Raises RuntimeError (or PyOpenGL's EGLError) where EGL gives no such context.
    """

    def __init__(self) -> None:
        from OpenGL import arrays

        egl = self._egl = _egl()
        config_attributes = arrays.GLintArray.asArray([
            egl.EGL_SURFACE_TYPE, egl.EGL_PBUFFER_BIT, egl.EGL_BLUE_SIZE, 8,
            egl.EGL_RED_SIZE, 8, egl.EGL_GREEN_SIZE, 8, egl.EGL_DEPTH_SIZE, 24,
            egl.EGL_COLOR_BUFFER_TYPE, egl.EGL_RGB_BUFFER,
            egl.EGL_RENDERABLE_TYPE, egl.EGL_OPENGL_BIT, egl.EGL_CONFORMANT, egl.EGL_OPENGL_BIT,
            egl.EGL_NONE])
        context_attributes = arrays.GLintArray.asArray([
            egl.EGL_CONTEXT_MAJOR_VERSION, 4, egl.EGL_CONTEXT_MINOR_VERSION, 1,
            egl.EGL_CONTEXT_OPENGL_PROFILE_MASK, egl.EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
            egl.EGL_NONE])
        self.display = _display(egl)
        major, minor, count = ctypes.c_long(), ctypes.c_long(), ctypes.c_long()
        configs = (egl.EGLConfig * 1)()
        if not egl.eglInitialize(self.display, major, minor):
            raise RuntimeError("eglInitialize failed")
        if not (egl.eglChooseConfig(self.display, config_attributes, configs, 1, count)
                and count.value >= 1):
            raise RuntimeError("EGL has no configuration for an OpenGL 4.1 context")
        if not egl.eglBindAPI(egl.EGL_OPENGL_API):
            raise RuntimeError("EGL cannot bind the OpenGL API")
        self.context = egl.eglCreateContext(self.display, configs[0], egl.EGL_NO_CONTEXT,
                                            context_attributes)
        if not self.context:
            raise RuntimeError("eglCreateContext gave no OpenGL 4.1 core context")
        self.make_current()

    def make_current(self) -> None:
        """Make this context the calling thread's current one."""
        egl = self._egl
        if not egl.eglMakeCurrent(self.display, egl.EGL_NO_SURFACE, egl.EGL_NO_SURFACE,
                                  self.context):
            raise RuntimeError("eglMakeCurrent failed")

    def destroy(self) -> None:
        """Release and destroy this context only.

        The display stays initialised: every renderer of the process shares it, and
        eglTerminate (what pyrender's delete_context also calls) would end their contexts.
        """
        egl = self._egl
        egl.eglMakeCurrent(self.display, egl.EGL_NO_SURFACE, egl.EGL_NO_SURFACE,
                           egl.EGL_NO_CONTEXT)
        egl.eglDestroyContext(self.display, self.context)
