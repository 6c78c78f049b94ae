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

out vec4 frag_color;

void main() {
    vec3 n = safe_normalize(v_normal, vec3(0.0, 1.0, 0.0));
    n = gl_FrontFacing ? n : -n;
    frag_color = vec4(blinn_phong(v_world, n, views[v_view].eye.xyz, kd, ks, shininess), 1.0);
}
