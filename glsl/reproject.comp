#version 430
// Stage 2a: forward-warp every reference pixel into every target view along its row
// (method notes: shift = dx * (1 - d_h / z) * W / w_zpp pixels), resolving overlaps
// with imageAtomicMin on the packed depth key. One invocation per reference pixel.
// The target view's nearest reference (rank 0) resolves into dense_keys. The next
// WARP_REFS - 1 by distance resolve into dense_links (free until holefill.comp turns it
// into links) with their rank above the depth in the key, so the nearer reference wins
// there; holefill.comp uses them where the nearest left a pixel empty, or saw only a
// farther surface with nothing like the nearer one beside it (an occluder outside its
// frame). Resolving every reference in one depth test instead would let each one's
// slightly different silhouette win, dilating foreground edges by the union of errors.
layout(local_size_x = WG_X, local_size_y = WG_Y, local_size_z = 1) in;

#include "common_gbuffer.glsl"
#include "common_camera.glsl"
#include "common_keys.glsl"

uniform sampler2DArray ref_depth;
layout(r32ui, binding = KEY_IMAGE) uniform coherent uimage2DArray dense_keys;
layout(r32ui, binding = LINK_IMAGE) uniform coherent uimage2DArray dense_others;
layout(std430, binding = RANK_BUFFER) readonly buffer Ranks { uint rank_of_ref[]; };  // [view * N_REFS + ref]
uniform int ref_view[N_REFS];      // camera index of each reference
uniform ivec2 view_size;
uniform float px_per_unit;         // W / w_zpp

void main() {
    ivec3 g = ivec3(gl_GlobalInvocationID);
    if (g.x >= ref_size.x || g.y >= ref_size.y) return;
    float d = texelFetch(ref_depth, g, 0).r;
    bool background = d <= 0.0;
    float z = background ? far_plane : linear_depth(d, near_plane, far_plane);
    // Nothing drawn = infinitely far: it moves with the full camera shift.
    float factor = background ? px_per_unit : (1.0 - zero_parallax / z) * px_per_unit;
    uint dbin = background ? DEPTH_MAX : depth_bin(z, near_plane, far_plane);
    float x_ref = view_offset(ref_view[g.z]);
    float center = float(g.x - ref_guard) + 0.5;   // in target-view pixels
    for (int v = 0; v < N_VIEWS; ++v) {
        float x = floor(center + (view_offset(v) - x_ref) * factor);
        if (!(x >= 0.0 && x < float(view_size.x))) continue;   // also rejects NaN
        int tx = int(x);
        uint rank = rank_of_ref[v * N_REFS + g.z];
        if (rank >= uint(WARP_REFS)) continue;
        if (rank == 0u) {
            imageAtomicMin(dense_keys, ivec3(tx, g.y, v), make_key(dbin, uint(g.z), uint(g.x)));
        } else {
            imageAtomicMin(dense_others, ivec3(tx, g.y, v), make_ranked_key(rank, dbin, uint(g.x)));
        }
    }
}
