// The list of the dense pixels the panel shows (stages/shown.py: shown.comp writes it,
// edges.comp and shade_list.comp run over it): after the count, one uint per pixel,
// (v * H + y) * W + x for views of ``size``.
#include "common_list_dispatch.glsl"

layout(std430, binding = SHOWN_LIST_BUFFER) buffer ShownList { uint shown_count; uint shown_entries[]; };

uint shown_entry(ivec3 g, ivec2 size) {
    return (uint(g.z) * uint(size.y) + uint(g.y)) * uint(size.x) + uint(g.x);
}

ivec3 shown_pixel(uint e, ivec2 size) {
    uint w = uint(size.x), h = uint(size.y);
    return ivec3(int(e % w), int((e / w) % h), int(e / (w * h)));
}
