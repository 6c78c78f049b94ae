#version 430
// Evaluation path of DIBR: the same warped colours as dibr_interleave.frag, written to
// every pixel of every dense view (one layer per view) so views can be compared.
#include "common_dibr.glsl"

flat in int v_layer;
uniform int layer_base;
out vec4 frag_color;

void main() {
    frag_color = vec4(dibr_color(layer_base + v_layer, ivec2(gl_FragCoord.xy)), 1.0);
}
