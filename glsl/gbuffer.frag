#version 430
// Stage 1: reference G-buffers (depth comes from the depth attachment).
#include "common_math.glsl"
#include "common_gbuffer.glsl"

in vec3 v_world;
in vec3 v_normal;
flat in int v_view;

uniform vec3 kd;
uniform vec3 ks;
uniform float shininess;
#ifdef HAS_DIFFUSE_TEXTURE
in vec2 v_uv;
uniform sampler2D diffuse_map;   // base colour: multiplies kd (hrtgl/materials.py)
#endif

layout(location = 0) out vec2 out_normal;
layout(location = 1) out uvec2 out_material;

void main() {
    vec3 n = safe_normalize(v_normal, vec3(0.0, 1.0, 0.0));
    n = gl_FrontFacing ? n : -n;
#ifdef HAS_DIFFUSE_TEXTURE
    vec3 kd_px = kd * texture(diffuse_map, v_uv).rgb;
#else
    vec3 kd_px = kd;
#endif
    out_normal = encode_normal(n);
    out_material = encode_material(kd_px, ks, shininess);
}
