#version 430
// Evaluation path: the same deferred shading as shade_interleave.frag, written to
// every pixel of every dense view (one layer per view) so views can be compared.
#include "common_deferred.glsl"

flat in int v_layer;
uniform int layer_base;
out vec4 frag_color;

void main() {
    frag_color = vec4(shade_dense(layer_base + v_layer, ivec2(gl_FragCoord.xy)), 1.0);
}
