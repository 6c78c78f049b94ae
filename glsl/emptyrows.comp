#version 430
// Stage 2a, after both bracketing passes of reproject.comp: find the dense pixels the
// bracketing pair left without a sample (the nearer reference's key empty, no other
// bracketing sample in the link image), the only ones farwarp.comp serves. Per target row
// (view v, row y) it marks them in a bit mask, records their range, and lists each row
// with any once, so that farwarp.comp works on those rows only. One invocation per 32
// pixels of a row (one mask word: llvmpipe's cost per workgroup would exceed the loads'
// with one pixel each); the buffer is cleared to 0 before the pass.
// EMPTYROWS_STEP == EMPTYROWS_SIZE, one invocation after it, writes farwarp.comp's indirect
// dispatch from the count (a workgroup per listed row, in rows of at most MAX_GROUPS; none
// where nothing is listed), so the frame never waits on reading the count back.
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_keys.glsl"

layout(r32ui, binding = KEY_IMAGE) uniform coherent uimage2DArray dense_keys;
layout(r32ui, binding = LINK_IMAGE) uniform coherent uimage2DArray dense_others;
layout(std430, binding = FAR_ROWS_BUFFER) buffer FarRows {
    uint listed;                          // rows in the list
    uint row_list[N_VIEWS * VIEW_H];      // v * VIEW_H + y of each such row, in no order
    uint first_not[N_VIEWS * VIEW_H];     // [v * VIEW_H + y]: ~(its first such column), 0 = none
    uint last_plus[N_VIEWS * VIEW_H];     // ... its last such column + 1
    uint marks[N_VIEWS * VIEW_H * MASK_WORDS];   // bit x % 32 of word [(v * VIEW_H + y) * MASK_WORDS + x / 32]: such a pixel
};

#if EMPTYROWS_STEP == EMPTYROWS_SIZE
layout(std430, binding = FAR_DISPATCH_BUFFER) writeonly buffer FarDispatch { uvec4 far_dispatch; };   // x, y, z
#include "common_list_dispatch.glsl"

void main() {
    far_dispatch = uvec4(in_rows(listed), 0u);
}
#else
void main() {
    ivec3 g = ivec3(gl_GlobalInvocationID);
    if (g.x >= MASK_WORDS) return;
    uint bits = 0u;
    for (int i = 0; i < 32; ++i) {
        ivec3 at = ivec3(g.x * 32 + i, g.y, g.z);
        if (at.x >= VIEW_W) break;
        if (imageLoad(dense_keys, at).r == EMPTY_KEY && imageLoad(dense_others, at).r == 0u) bits |= 1u << uint(i);
    }
    if (bits == 0u) return;
    uint row = uint(g.z * VIEW_H + g.y);
    marks[row * uint(MASK_WORDS) + uint(g.x)] = bits;
    atomicMax(first_not[row], ~uint(g.x * 32 + findLSB(bits)));
    if (atomicMax(last_plus[row], uint(g.x * 32 + findMSB(bits) + 1)) == 0u) row_list[atomicAdd(listed, 1u)] = row;
}
#endif
