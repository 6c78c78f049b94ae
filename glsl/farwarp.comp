#version 430
// Stage 2a, last pass: the references farther than both bracketing ones serve the pixels
// that the bracketing pair left without a sample, and nothing else (emptyrows.comp listed
// the rows that have any, with the range of such columns). One workgroup per (listed row,
// farther rank): it walks the reference row's columns that can land in that range (from the
// nearest depth in the row, depthbounds.comp), warps them as reproject.comp does (the same
// shift and landing test), and keeps a sample only where the pixel is still without a
// bracketing sample. It resolves in the link image with its rank above the depth (the
// nearest farther reference wins), complemented as there (imageAtomicMax).
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_gbuffer.glsl"
#include "common_camera.glsl"
#include "common_keys.glsl"

uniform sampler2DArray ref_depth;
layout(r32ui, binding = KEY_IMAGE) uniform coherent uimage2DArray dense_keys;
layout(r32ui, binding = LINK_IMAGE) uniform coherent uimage2DArray dense_others;
layout(std430, binding = REF_OF_RANK_BUFFER) readonly buffer RefOfRank { uint ref_of_rank[]; };  // [view * N_REFS + rank]
layout(std430, binding = FAR_ROWS_BUFFER) readonly buffer FarRows {
    uint listed;
    uint row_list[N_VIEWS * VIEW_H];
    uint first_not[N_VIEWS * VIEW_H];
    uint last_plus[N_VIEWS * VIEW_H];
};
layout(std430, binding = BOUNDS_BUFFER) readonly buffer Bounds { float bounds[]; };   // depthbounds.comp
uniform int ref_view[N_REFS];      // camera index of each reference
uniform ivec2 view_size;
uniform float px_per_unit;         // W / w_zpp

void main() {
    uint entry = gl_WorkGroupID.z * gl_NumWorkGroups.y + gl_WorkGroupID.y;
    if (entry >= listed) return;
    uint row = row_list[entry];
    int v = int(row) / VIEW_H;
    int y = int(row) % VIEW_H;
    int nearer = int(ref_of_rank[v * N_REFS]);
    // farther references start at rank 2, at rank 1 in a reference's own view
    uint rank = uint(ref_view[nearer] == v ? 1 : 2) + gl_WorkGroupID.x;
    if (rank >= uint(WARP_REFS)) return;
    int r = int(ref_of_rank[v * N_REFS + int(rank)]);
    float xa = float(~first_not[row]), xb = float(last_plus[row]);
    float x_ref = view_offset(ref_view[r]);
    float dx = view_offset(v) - x_ref;
    // a column c lands at c - guard + 0.5 + dx * factor, factor in [f_near, px_per_unit]
    float z_near = bounds[(r * VIEW_H + y) * BOUNDS_STRIDE];
    float f_near = z_near < FREE_INF ? (1.0 - zero_parallax / z_near) * px_per_unit : px_per_unit;
    float s_lo = min(dx * f_near, dx * px_per_unit), s_hi = max(dx * f_near, dx * px_per_unit);
    int c0 = max(int(floor(xa + float(ref_guard) - 0.5 - s_hi)) - 1, 0);
    int c1 = min(int(ceil(xb + float(ref_guard) - 0.5 - s_lo)) + 2, ref_size.x);
    for (int c = c0 + int(gl_LocalInvocationID.x); c < c1; c += WG_X) {
        float d = texelFetch(ref_depth, ivec3(c, y, r), 0).r;
        bool background = d <= 0.0;
        float z = background ? far_plane : linear_depth(d, near_plane, far_plane);
        float factor = background ? px_per_unit : (1.0 - zero_parallax / z) * px_per_unit;
        float center = float(c - ref_guard) + 0.5;
        float x = floor(center + (view_offset(v) - x_ref) * factor);
        if (!(x >= xa && x < xb)) continue;   // also rejects NaN
        ivec3 at = ivec3(int(x), y, v);
        if (imageLoad(dense_keys, at).r != EMPTY_KEY) continue;
        uint o = imageLoad(dense_others, at).r;
        // still without a bracketing sample (a reference's own view has no other one)
        if (o != 0u && ranked_rank(~o) < 2u && ref_view[nearer] != v) continue;
        uint dbin = background ? DEPTH_MAX : depth_bin(z, near_plane, far_plane);
        imageAtomicMax(dense_others, at, ~make_ranked_key(rank, dbin, uint(c)));
    }
}
