#version 430
// Stage 3 of the two-pass panel path for a panel frame: the deferred shading of
// common_deferred.glsl, for the dense pixels the panel shows alone (shown.comp's list,
// (v * H + y) * W + x), into the RGBA8 colour array the interleave pass reads (the others
// are never read). llvmpipe runs every lane of a fragment pass whatever it shows, so this
// is what skips the rest.
// SHADE_LIST_STEP == SHADE_LIST_SHOWN: one invocation per listed pixel.
// SHADE_LIST_BLOCKS (--resolve trace, after edges.comp): a workgroup per surface block
//   (common_shown_list.glsl), dispatched indirectly; the colour array holds the background
//   elsewhere (stages/shade.py clears it to that), which is what every pixel of the other
//   blocks shows.
// SHADE_LIST_COMPACT: before, one invocation per block of the shown list, listing the
//   surface blocks edges.comp flagged; SHADE_LIST_SIZE: then one invocation, writing the
//   dispatch's size from the blocks listed.
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_shown_list.glsl"

#if SHADE_LIST_STEP == SHADE_LIST_COMPACT
void main() {
    uint b = list_invocation();
    if (b * uint(SURFACE_BLOCK) < shown_count && surface_flags[b] != 0u) surface_blocks[atomicAdd(block_dispatch.w, 1u)] = b;
}
#elif SHADE_LIST_STEP == SHADE_LIST_SIZE
void main() {
    block_dispatch.xyz = in_rows(block_dispatch.w);
}
#else
#include "common_deferred.glsl"

layout(rgba8, binding = COLOR_IMAGE) uniform writeonly image2DArray colors;

void main() {
#if SHADE_LIST_STEP == SHADE_LIST_BLOCKS
    uint b = list_workgroup();
    if (b >= block_dispatch.w) return;    // (the last row of workgroups runs past the list)
    uint i = surface_blocks[b] * uint(SURFACE_BLOCK) + gl_LocalInvocationID.x;
#else
    uint i = list_invocation();
#endif
    if (i >= shown_count) return;
    ivec3 g = index_pixel(shown_entry_at(i), ivec2(VIEW_W, VIEW_H));
    imageStore(colors, g, vec4(shade_dense(g.z, g.xy), 1.0));
}
#endif
