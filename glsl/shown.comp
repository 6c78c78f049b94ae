#version 430
// Which dense samples the panel shows (stage 4's map read backwards): SHOWN_PASS ==
// SHOWN_MARK, one invocation per panel pixel, marks the view pixel each of its three
// subpixels takes its channel from (common_interleave.glsl, the functions the panel
// passes use) in an r8ui array of the dense views' size cleared to 0; SHOWN_PASS ==
// SHOWN_LIST, one invocation per dense pixel, lists the marked ones, (v * H + y) * W + x,
// with an atomic counter. A panel frame traces only marked pixels (common_trace_list.glsl)
// and, two-pass, shades only listed ones (shade_list.comp).
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

uniform ivec2 view_size;

#if SHOWN_PASS == SHOWN_MARK
#include "common_interleave.glsl"

layout(r8ui, binding = SHOWN_IMAGE) uniform writeonly uimage2DArray shown;

void main() {
    ivec2 panel_px = ivec2(gl_GlobalInvocationID.xy);
    if (panel_px.x >= panel_size.x) return;
    int l = panel_size.y - 1 - panel_px.y;
    for (int i = 0; i < 3; ++i) {
        int view = subpixel_view(3 * panel_px.x + i, l);
        imageStore(shown, ivec3(subpixel_source(panel_px, i, view_size), view), uvec4(1u));
    }
}
#else
layout(r8ui, binding = SHOWN_IMAGE) uniform readonly uimage2DArray shown;
#include "common_shown_list.glsl"

void main() {
    ivec3 g = ivec3(gl_GlobalInvocationID);
    if (g.x >= view_size.x) return;
    if (imageLoad(shown, g).r != 0u) {
        uint slot = atomicAdd(shown_count, 1u);
        shown_entries[slot] = shown_entry(g, view_size);
    }
}
#endif
