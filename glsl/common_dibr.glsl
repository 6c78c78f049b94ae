// Colour+depth DIBR (the baseline HRT is compared against): the reference views are
// shaded from their own eyes first, then their colours are warped. The dense view is
// read exactly as HRT reads it (common_dense.glsl); only what is mixed differs: HRT
// mixes G-buffer attributes and shades afterwards, DIBR mixes finished colours.
#include "common_dense.glsl"

uniform sampler2DArray ref_color;   // the M shaded reference views (RGBA8, one layer each)
uniform vec3 background;

vec3 dibr_color(int view, ivec2 px) {
    DenseLookup q = dense_lookup(view, px);
    vec3 a = texelFetch(ref_color, q.a, 0).rgb;
    vec3 b = texelFetch(ref_color, q.b, 0).rgb;
    return q.bg ? background : mix(a, b, q.t);
}
