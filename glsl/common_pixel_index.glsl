// A dense pixel's index in the dense views of ``size``: (v * H + y) * W + x, one uint. The
// entries of the shown list (common_shown_list.glsl) and of the trace list
// (common_trace_list.glsl, resolve.comp) are such indices; the rig keeps N x W x H under
// 2^29 (a 4-byte view array within 2 GiB, hrtgl/rig.py), so every index fits.

uint pixel_index(ivec3 g, ivec2 size) {
    return (uint(g.z) * uint(size.y) + uint(g.y)) * uint(size.x) + uint(g.x);
}

ivec3 index_pixel(uint e, ivec2 size) {
    uint w = uint(size.x), h = uint(size.y);
    return ivec3(int(e % w), int((e / w) % h), int(e / (w * h)));
}
