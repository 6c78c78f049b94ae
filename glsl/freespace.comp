#version 430
// Stage 2b: the free-space test of background samples (common_freespace.glsl), one
// invocation per dense pixel, after reproject.comp and before holefill.comp. Where the
// nearest reference's sample or the other references' best sample is background and
// neither bracketing reference sees the pixel's whole ray free, the sample is withdrawn: the nearest one's
// becomes UNPROVEN_KEY (holefill.comp treats it as a hole, and shows it only in a row
// with nothing else), the other references' becomes empty (0 in the complemented link
// image, reproject.comp).
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_keys.glsl"
#include "common_gbuffer.glsl"
#include "common_camera.glsl"

layout(r32ui, binding = KEY_IMAGE) uniform coherent uimage2DArray dense_keys;
layout(r32ui, binding = LINK_IMAGE) uniform coherent uimage2DArray dense_links;
layout(std430, binding = REF_OF_RANK_BUFFER) readonly buffer RefOfRank { uint ref_of_rank[]; };  // [view * N_REFS + rank]
uniform sampler2DArray ref_depth;
uniform int ref_view[N_REFS];      // camera index of each reference
uniform float px_per_unit;         // W / w_zpp
uniform float far_depth;           // no surface is farther (hrtgl/stages/geometry.py farthest_depth)

#include "common_freespace.glsl"

void main() {
    ivec3 g = ivec3(gl_GlobalInvocationID);
    if (g.x >= VIEW_W || g.y >= VIEW_H) return;
    uint key = imageLoad(dense_keys, g).r;
    uint ranked = ~imageLoad(dense_links, g).r;   // complemented (reproject.comp)
    bool bg_key = key != EMPTY_KEY && key_depth(key) == DEPTH_MAX;
    bool bg_other = ranked != EMPTY_KEY && ranked_depth(ranked) == DEPTH_MAX;
    if (!(bg_key || bg_other) || background_seen(g.z, g.x, g.y)) return;
    if (bg_key) imageStore(dense_keys, g, uvec4(UNPROVEN_KEY));
    if (bg_other) imageStore(dense_links, g, uvec4(0u));
}
