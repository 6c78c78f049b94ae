#version 430
// Which dense samples the panel shows (stage 4's map read backwards, for stage 2c): one
// invocation per panel pixel marks the view pixel each of its three subpixels takes its
// channel from (common_interleave.glsl, the same functions the panel passes use), in an
// r8ui array of the dense views' size cleared to 0. Where the views hold more pixels than
// the panel shows of them (the seed's 100 views of 1024x768 on the 8K panel: 56 %), the
// trace lists only shown pixels for a panel (common_trace_list.glsl).
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_interleave.glsl"

layout(r8ui, binding = SHOWN_IMAGE) uniform writeonly uimage2DArray shown;
uniform ivec2 view_size;

void main() {
    ivec2 panel_px = ivec2(gl_GlobalInvocationID.xy);
    if (panel_px.x >= panel_size.x) return;
    int l = panel_size.y - 1 - panel_px.y;
    for (int i = 0; i < 3; ++i) {
        int view = subpixel_view(3 * panel_px.x + i, l);
        imageStore(shown, ivec3(subpixel_source(panel_px, i, view_size), view), uvec4(1u));
    }
}
