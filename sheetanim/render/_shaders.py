"""GLSL sources of :class:`sheetanim.render.FrameRenderer`'s passes (text only: no GL here).

* The bone pass writes exact view depth (``R32F``) and the bone of the face under each pixel
  (``R16I``, looked up in a buffer texture by ``gl_PrimitiveID``); compiled with ``PAINTED``
  defined it also interpolates per-vertex colours into a third target (``RGBA8``), with
  ``TEXTURED`` it samples a :class:`~sheetanim.render.SurfaceTexture` there instead: two
  images at per-vertex texture coordinates (interpolated like any UV map), blended by
  per-vertex weights.
* The colour pass interpolates per-vertex colours and writes the face under each pixel
  (``R32I``).
"""

# The bone pass; with PAINTED defined it also interpolates per-vertex colours into a third
# target, so a frame's colour fill costs no second rasterisation (most of a software pass).
BONE_VERTEX_SOURCE = """
#version 410 core
//DEFINES
layout(location = 0) in vec3 position;
uniform mat4 world_to_camera;
uniform mat4 projection;
out float view_depth;
#ifdef PAINTED
layout(location = 1) in vec4 colour;
out vec4 vertex_colour;
#endif
#ifdef TEXTURED
layout(location = 2) in vec4 coordinates;
layout(location = 3) in vec2 weights;
out vec4 texture_coordinates;
out vec2 image_weights;
#endif
void main() {
    vec4 cam = world_to_camera * vec4(position, 1.0);
    view_depth = -cam.z;
#ifdef PAINTED
    vertex_colour = colour;
#endif
#ifdef TEXTURED
    texture_coordinates = coordinates;
    image_weights = weights;
#endif
    gl_Position = projection * cam;
}
"""

BONE_FRAGMENT_SOURCE = """
#version 410 core
//DEFINES
uniform isamplerBuffer face_bones;
in float view_depth;
layout(location = 0) out float depth_out;
layout(location = 1) out int bone_out;
#ifdef PAINTED
in vec4 vertex_colour;
layout(location = 2) out vec4 colour_out;
#endif
#ifdef TEXTURED
uniform sampler2D image0;
uniform sampler2D image1;
in vec4 texture_coordinates;
in vec2 image_weights;
layout(location = 2) out vec4 colour_out;
#endif
void main() {
    depth_out = view_depth;
    bone_out = texelFetch(face_bones, gl_PrimitiveID).r;
#ifdef PAINTED
    colour_out = vertex_colour;
#endif
#ifdef TEXTURED
    float total = max(image_weights.x + image_weights.y, 1e-6);
    vec3 rgb = (image_weights.x * texture(image0, texture_coordinates.xy).rgb
                + image_weights.y * texture(image1, texture_coordinates.zw).rgb) / total;
    colour_out = vec4(rgb, 1.0);
#endif
}
"""

VERTEX_SHADER, PAINTED_VERTEX_SHADER, TEXTURED_VERTEX_SHADER = (
    BONE_VERTEX_SOURCE.replace("//DEFINES", d)
    for d in ("", "#define PAINTED", "#define TEXTURED"))
FRAGMENT_SHADER, PAINTED_FRAGMENT_SHADER, TEXTURED_FRAGMENT_SHADER = (
    BONE_FRAGMENT_SOURCE.replace("//DEFINES", d)
    for d in ("", "#define PAINTED", "#define TEXTURED"))


COLOUR_VERTEX_SHADER = """
#version 410 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec4 colour;
uniform mat4 world_to_camera;
uniform mat4 projection;
out vec4 vertex_colour;
void main() {
    vertex_colour = colour;
    gl_Position = projection * (world_to_camera * vec4(position, 1.0));
}
"""

COLOUR_FRAGMENT_SHADER = """
#version 410 core
in vec4 vertex_colour;
layout(location = 0) out vec4 colour_out;
layout(location = 1) out int face_out;
void main() {
    colour_out = vertex_colour;
    face_out = gl_PrimitiveID;
}
"""
