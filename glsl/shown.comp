#version 430
// Which dense samples the panel shows (stage 4's map read backwards): SHOWN_PASS ==
// SHOWN_MARK, one invocation per panel pixel, marks the view pixel each of its three
// subpixels takes its channel from (common_interleave.glsl, the functions the panel
// passes use) in an r8ui array of the dense views' size cleared to 0; SHOWN_PASS ==
// SHOWN_LIST, one invocation per dense view row, lists the row's marked pixels,
// (v * H + y) * W + x, in order, at a place an atomic counter gives the row (so that a
// run of entries is a run of neighbouring pixels: shade_list.comp's surface blocks). A
// panel frame traces only marked pixels (common_trace_list.glsl) and, two-pass, shades
// only listed ones (shade_list.comp).
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

uniform ivec2 view_size;

#if SHOWN_PASS == SHOWN_MARK
#include "common_interleave.glsl"

layout(r8ui, binding = SHOWN_IMAGE) uniform writeonly uimage2DArray shown;

void main() {
    ivec2 panel_px = ivec2(gl_GlobalInvocationID.xy);
    if (panel_px.x >= panel_size.x) return;
    int l = panel_size.y - 1 - panel_px.y;
    ivec3 views = subpixel_views(panel_px.x, l);
    for (int i = 0; i < 3; ++i) {
        int view = views[i];
        imageStore(shown, ivec3(subpixel_source(panel_px, i, view_size), view), uvec4(1u));
    }
}
#else
layout(r8ui, binding = SHOWN_IMAGE) uniform readonly uimage2DArray shown;
#include "common_shown_list.glsl"

void main() {
    uint row = list_invocation();
    int layers = imageSize(shown).z;
    if (row >= uint(view_size.y * layers)) return;
    ivec3 g = ivec3(0, int(row % uint(view_size.y)), int(row / uint(view_size.y)));
    uint marked = 0u;
    for (g.x = 0; g.x < view_size.x; ++g.x) marked += imageLoad(shown, g).r;
    uint slot = atomicAdd(shown_count, marked);
    for (g.x = 0; g.x < view_size.x; ++g.x) {
        if (imageLoad(shown, g).r != 0u) shown_entries[slot++] = pixel_index(g, view_size);
    }
}
#endif
