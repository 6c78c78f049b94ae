#version 430
// Stage 3 of the two-pass panel path for a panel frame: the deferred shading of
// common_deferred.glsl, for the dense pixels the panel shows alone (shown.comp's list,
// (v * H + y) * W + x), into the RGBA8 colour array the interleave pass reads (the others
// are never read). One invocation per listed pixel; llvmpipe runs every lane of a
// fragment pass whatever it shows, so this is what skips the rest.
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_deferred.glsl"

layout(std430, binding = SHOWN_LIST_BUFFER) readonly buffer ShownList { uint count; uint entries[]; };
layout(rgba8, binding = COLOR_IMAGE) uniform writeonly image2DArray colors;
uniform int row_invocations;   // invocations per row of the dispatch (its x size times WG_X)

void main() {
    uint i = gl_GlobalInvocationID.y * uint(row_invocations) + gl_GlobalInvocationID.x;
    if (i >= count) return;
    uint e = entries[i];
    uint w = uint(view_size.x), h = uint(view_size.y);
    ivec2 px = ivec2(int(e % w), int((e / w) % h));
    int view = int(e / (w * h));
    imageStore(colors, ivec3(px, view), vec4(shade_dense(view, px), 1.0));
}
