// The list of the dense pixels the panel shows (stages/shown.py: shown.comp writes it,
// edges.comp and shade_list.comp run over it): after the count, one uint per pixel,
// (v * H + y) * W + x for views of ``size``, each view row's pixels together and in order.
// And, per frame, the surface blocks: the blocks of SURFACE_BLOCK consecutive entries of
// that list in which some pixel will show a surface. edges.comp flags them (a uint per
// block, cleared before), shade_list.comp lists the flagged ones (SHADE_LIST_COMPACT),
// sizes its dispatch over them (SHADE_LIST_SIZE: block_dispatch's workgroups x, y, z; its
// w: the blocks listed) and shades them alone, the colour array holding the background
// elsewhere (SHADE_LIST_BLOCKS).
#include "common_list_dispatch.glsl"
#include "common_pixel_index.glsl"

layout(std430, binding = SHOWN_LIST_BUFFER) buffer ShownList { uint shown_count; uint shown_entries[]; };
// The passes that run over the list read its entries as texels of a buffer texture over the
// same buffer (texel 0 the count): on llvmpipe a storage-buffer load whose index differs
// from lane to lane is a loop over the lanes, a texel fetch one gather (knot at the seed rig,
// four runs of 2-6 rounds in one process, rotating: edges.comp 4 % and the shading 7 % faster
// on average, run to run -13 % to +2 % and -16 % to -1 %: a noisy machine).
layout(binding = UNIT_SHOWN_LIST) uniform usamplerBuffer shown_texels;   // (moderngl sets no samplerBuffer uniform)
layout(std430, binding = SURFACE_BLOCKS_BUFFER) buffer SurfaceBlocks { uvec4 block_dispatch; uint surface_blocks[]; };
layout(std430, binding = SURFACE_FLAGS_BUFFER) buffer SurfaceFlags { uint surface_flags[]; };

// Entry i of the list (as the passes that run over it read it).
uint shown_entry_at(uint i) {
    return texelFetch(shown_texels, int(i) + 1).r;
}
