#version 430
// Stage 2a, last pass: the references that do not bracket a target view (farther than
// both bracketing ones) serve the pixels that the bracketing pair left without a sample,
// and nothing else (emptyrows.comp found them). Warped as in reproject.comp (the same
// shift, key and landing test), one invocation per reference pixel, looping over only
// the views whose row y has such pixels; a sample lands only where the pixel is still
// without a bracketing sample, and resolves in the link image with its rank above the
// depth (the nearest farther reference wins), complemented as there (imageAtomicMax).
layout(local_size_x = WG_X, local_size_y = WG_Y, local_size_z = 1) in;

#include "common_gbuffer.glsl"
#include "common_camera.glsl"
#include "common_keys.glsl"

uniform sampler2DArray ref_depth;
layout(r32ui, binding = KEY_IMAGE) uniform coherent uimage2DArray dense_keys;
layout(r32ui, binding = LINK_IMAGE) uniform coherent uimage2DArray dense_others;
layout(std430, binding = RANK_BUFFER) readonly buffer Ranks { uint rank_of_ref[]; };  // [view * N_REFS + ref]
layout(std430, binding = FAR_ROWS_BUFFER) readonly buffer FarRows {
    uint views_of_row[VIEW_H * VIEW_WORDS];
    uint first_not[N_VIEWS * VIEW_H];
    uint last_plus[N_VIEWS * VIEW_H];
};
uniform int ref_view[N_REFS];      // camera index of each reference
uniform ivec4 warp_span[N_REFS];   // views reference r brackets [x, y) (reproject.comp)
uniform ivec2 view_size;
uniform float px_per_unit;         // W / w_zpp

bool is_reference_view(int v) {
    for (int i = 0; i < N_REFS; ++i) {
        if (ref_view[i] == v) return true;
    }
    return false;
}

void main() {
    ivec3 g = ivec3(gl_GlobalInvocationID);
    if (g.x >= ref_size.x || g.y >= ref_size.y) return;
    float d = texelFetch(ref_depth, g, 0).r;
    bool background = d <= 0.0;
    float z = background ? far_plane : linear_depth(d, near_plane, far_plane);
    float factor = background ? px_per_unit : (1.0 - zero_parallax / z) * px_per_unit;
    uint dbin = background ? DEPTH_MAX : depth_bin(z, near_plane, far_plane);
    float x_ref = view_offset(ref_view[g.z]);
    float center = float(g.x - ref_guard) + 0.5;
    ivec4 span = warp_span[g.z];
    // the views this pixel can land in, as in reproject.comp
    int lo = 0, hi = N_VIEWS;
    float step = spacing * factor;
    if (abs(step) > 1e-2) {
        float a = -center / step, b = (float(view_size.x) - center) / step;
        float vr = float(ref_view[g.z]);
        lo = max(lo, int(clamp(floor(vr + min(a, b)), -2.0, float(N_VIEWS + 2))) - 1);
        hi = min(hi, int(clamp(ceil(vr + max(a, b)), -2.0, float(N_VIEWS + 2))) + 2);
    }
    for (int w = lo / 32; w <= (hi - 1) / 32 && w < VIEW_WORDS; ++w) {
        uint bits = views_of_row[g.y * VIEW_WORDS + w];
        while (bits != 0u) {
            int v = w * 32 + findLSB(bits);
            bits &= bits - 1u;
            if (v < lo || v >= hi || (v >= span.x && v < span.y)) continue;   // out of reach, or bracketing
            float x = floor(center + (view_offset(v) - x_ref) * factor);
            uint row = uint(v * VIEW_H + g.y);
            if (!(x >= float(~first_not[row]) && x < float(last_plus[row]))) continue;   // also rejects NaN
            ivec3 at = ivec3(int(x), g.y, v);
            if (imageLoad(dense_keys, at).r != EMPTY_KEY) continue;
            uint rank = rank_of_ref[v * N_REFS + g.z];
            if (rank >= uint(WARP_REFS)) continue;
            uint o = imageLoad(dense_others, at).r;
            // still without a bracketing sample (a reference's own view has no other one)
            if (o != 0u && ranked_rank(~o) < 2u && !is_reference_view(v)) continue;
            imageAtomicMax(dense_others, at, ~make_ranked_key(rank, dbin, uint(g.x)));
        }
    }
}
