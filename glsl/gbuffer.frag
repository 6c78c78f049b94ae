#version 430
// Stage 1: reference G-buffers (depth comes from the depth attachment; the rest is one
// RGBA32UI texel, common_gbuffer.glsl).
#include "common_math.glsl"
#include "common_gbuffer.glsl"

in vec3 v_world;
in vec3 v_normal;
flat in int v_view;

uniform int material_index;   // the part's material in the scene's table
uniform float near_plane;
uniform float far_plane;
#ifdef HAS_DIFFUSE_TEXTURE
in vec2 v_uv;
uniform sampler2D diffuse_map;   // base colour: multiplies kd (hrtgl/materials.py)
#endif

layout(location = 0) out uvec4 out_attributes;

void main() {
    vec3 n = safe_normalize(v_normal, vec3(0.0, 1.0, 0.0));
    n = gl_FrontFacing ? n : -n;
#ifdef HAS_DIFFUSE_TEXTURE
    vec3 tex = texture(diffuse_map, v_uv).rgb;
#else
    vec3 tex = vec3(1.0);
#endif
    out_attributes = encode_attributes(n, tex, material_index, linear_depth(gl_FragCoord.z, near_plane, far_plane));
}
