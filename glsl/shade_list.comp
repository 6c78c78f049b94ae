#version 430
// Stage 3 of the two-pass panel path for a panel frame: the deferred shading of
// common_deferred.glsl, for the dense pixels the panel shows alone (shown.comp's list,
// (v * H + y) * W + x), into the RGBA8 colour array the interleave pass reads (the others
// are never read). One invocation per listed pixel; llvmpipe runs every lane of a
// fragment pass whatever it shows, so this is what skips the rest.
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_deferred.glsl"

#include "common_shown_list.glsl"

layout(rgba8, binding = COLOR_IMAGE) uniform writeonly image2DArray colors;

void main() {
    uint i = list_invocation();
    if (i >= shown_count) return;
    ivec3 g = shown_pixel(shown_entries[i], view_size);
    imageStore(colors, g, vec4(shade_dense(g.z, g.xy), 1.0));
}
