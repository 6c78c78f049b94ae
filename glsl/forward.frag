#version 430
// ECVIR: forward Blinn-Phong shading of every view (the ground truth).
#include "common_views.glsl"
#include "common_shading.glsl"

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

out vec4 frag_color;

void main() {
    vec3 n = safe_normalize(v_normal, vec3(0.0, 1.0, 0.0));
    n = gl_FrontFacing ? n : -n;
#ifdef HAS_DIFFUSE_TEXTURE
    vec3 kd_px = kd * texture(diffuse_map, v_uv).rgb;
#else
    vec3 kd_px = kd;
#endif
    frag_color = vec4(blinn_phong(v_world, n, views[v_view].eye.xyz, kd_px, ks, shininess), 1.0);
}
