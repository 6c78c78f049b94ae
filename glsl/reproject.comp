#version 430
// Stage 2a: forward-warp reference pixels into the target views that they bracket, along
// the row (method notes: shift = dx * (1 - d_h / z) * W / w_zpp pixels), resolving overlaps
// with imageAtomicMin on the packed depth key. One invocation per reference pixel, looping
// over the views it can land in (the bracketed views of hrtgl/cameras.py warp_spans, less
// those its shift carries it out of).
// WARP_PASS == 0: into the views this reference is the nearer bracketing reference of
//   (rank 0), resolved in dense_keys.
// WARP_PASS == 1 (after pass 0 and a barrier): into the views it is the other bracketing
//   reference of (rank 1), resolved in dense_others, only where the nearer one left the
//   pixel empty or saw something farther than this sample (holefill.comp uses the rank-1
//   sample only there; nowhere else can it change what the pixel shows). dense_others holds
//   the bitwise complement of the ranked key, resolved with imageAtomicMax, so that a pixel
//   nothing reached holds 0, what holefill.comp leaves in a reached pixel's link.
// Resolving both references in one depth test instead would let each one's slightly
// different silhouette win, dilating foreground edges by the union of errors. The farther
// references serve only what the bracketing pair leaves empty (emptyrows.comp, farwarp.comp).
layout(local_size_x = WG_X, local_size_y = WG_Y, local_size_z = 1) in;

#include "common_gbuffer.glsl"
#include "common_camera.glsl"
#include "common_keys.glsl"

uniform sampler2DArray ref_depth;
layout(r32ui, binding = KEY_IMAGE) uniform coherent uimage2DArray dense_keys;
layout(r32ui, binding = LINK_IMAGE) uniform coherent uimage2DArray dense_others;
uniform int ref_view[N_REFS];      // camera index of each reference
uniform ivec4 warp_span[N_REFS];   // views reference r brackets [x, y), nearer of the pair for [z, w)
uniform ivec2 view_size;
uniform float px_per_unit;         // W / w_zpp

float center;       // this pixel's centre, in target-view pixels of the reference's own view
float factor;       // its shift per unit of camera offset
float x_ref;        // the reference camera's offset
uint dbin;

// The target column in view v, or -1 outside the view.
int target_x(int v) {
    float x = floor(center + (view_offset(v) - x_ref) * factor);
    return (x >= 0.0 && x < float(view_size.x)) ? int(x) : -1;   // also rejects NaN
}

#if WARP_PASS == 1
void warp_other(int v, int y, uint other) {
    int tx = target_x(v);
    if (tx < 0) return;
    ivec3 at = ivec3(tx, y, v);
    uint here = imageLoad(dense_keys, at).r;
    if (here != EMPTY_KEY && int(key_depth(here)) <= int(dbin) + SAME_SURFACE_BINS) return;
    imageAtomicMax(dense_others, at, other);
}
#endif

void main() {
    ivec3 g = ivec3(gl_GlobalInvocationID);
    if (g.x >= ref_size.x || g.y >= ref_size.y) return;
    float d = texelFetch(ref_depth, g, 0).r;
    bool background = d <= 0.0;
    float z = background ? far_plane : linear_depth(d, near_plane, far_plane);
    // Nothing drawn = infinitely far: it moves with the full camera shift.
    factor = background ? px_per_unit : parallax(z) * px_per_unit;
    dbin = background ? DEPTH_MAX : depth_bin(z, near_plane, far_plane);
    x_ref = view_offset(ref_view[g.z]);
    center = float(g.x - ref_guard) + 0.5;
    ivec4 span = warp_span[g.z];
    // The views whose target row this pixel can land in, widened by a view on each side
    // (target_x decides): x = center + (v - v_ref) * step.
    int lo = span.x, hi = span.y;
    float step = spacing * factor;
    if (abs(step) > 1e-2) {
        float a = -center / step, b = (float(view_size.x) - center) / step;
        float vr = float(ref_view[g.z]);
        lo = max(lo, int(clamp(floor(vr + min(a, b)), -2.0, float(N_VIEWS + 2))) - 1);
        hi = min(hi, int(clamp(ceil(vr + max(a, b)), -2.0, float(N_VIEWS + 2))) + 2);
    }
#if WARP_PASS == 0
    uint key = make_key(dbin, uint(g.z), uint(g.x));
    for (int v = max(lo, span.z); v < min(hi, span.w); ++v) {
        int tx = target_x(v);
        if (tx >= 0) imageAtomicMin(dense_keys, ivec3(tx, g.y, v), key);
    }
#else
    uint other = ~make_ranked_key(1u, dbin, uint(g.x));
    for (int v = lo; v < min(hi, span.z); ++v) warp_other(v, g.y, other);
    for (int v = max(lo, span.w); v < hi; ++v) warp_other(v, g.y, other);
#endif
}
