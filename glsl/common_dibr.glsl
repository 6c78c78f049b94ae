// Colour+depth DIBR (the baseline HRT is compared against): the reference views are
// shaded from their own eyes first, then their colours are warped. The dense view is
// read exactly as HRT reads it (common_dense.glsl); only what is mixed differs: HRT
// mixes G-buffer attributes and shades afterwards, DIBR mixes finished colours.
#include "common_dense.glsl"

uniform sampler2DArray ref_depth;   // the shaded references' depth (reversed-Z window depth)
uniform sampler2DArray ref_color;   // the M shaded reference views (RGBA8, one layer each)
uniform vec3 background;

float dibr_ref_z(ivec3 at, out bool drawn) {
    return depth_texel_z(texelFetch(ref_depth, at, 0).r, near_plane, far_plane, drawn);
}

vec3 dibr_color(int view, ivec2 px) {
    DenseKeys k = dense_keys_at(view, px);
    bool a_drawn, b_drawn;
    float za = dibr_ref_z(k.a, a_drawn);
    DensePartner p = dense_partner(k, view, px, za);
    float zb = dibr_ref_z(p.b, b_drawn);
    DenseLookup q = dense_weights(k, p, za, zb, b_drawn);
    vec3 a = texelFetch(ref_color, q.a, 0).rgb;
    vec3 b = texelFetch(ref_color, q.b, 0).rgb;
    return q.bg ? background : mix(a, b, q.t);
}
