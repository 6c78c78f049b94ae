#version 430
// Stage 2c, --resolve trace, after resolve.comp's first round: the trace's second round. The
// warped samples beside a traced pixel whose hit lies in front of them, surface or
// background, are listed for resolve.comp to trace too (grow_round): what the trace found
// there, no reference put in the dense view, and it may reach over the neighbour as well
// (the edge of one of deep's poles, whose warped samples fell a pixel short of it, showed
// the wall beside its traced pixels; at 120 degrees, 16 views of 256x192, a pole that no
// reference put in view 7 showed the sky in a column beside its traced pixels, where the
// pair's depth proved the rays free: that view 32.80 -> 56.4 dB once background samples
// are taken too, 113 more rays). GROW_STEP == GROW_LIST: one invocation per pixel the first
// round traced (dispatched as that round was), reading keys, writing none, so that what it
// lists does not depend on the order of invocations; GROW_STEP == GROW_SIZE: one invocation,
// the second round's dispatch from the count (none past the list's capacity).
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_list_dispatch.glsl"
#include "common_keys.glsl"
#include "common_trace_list.glsl"

// the second round: its workgroups and pixels, and where its entries start (resolve.comp's
// size step keeps the first round's count there)
layout(std430, binding = GROW_BUFFER) buffer Grow { uvec4 grow_dispatch; uint grow_first; };

#if GROW_STEP == GROW_SIZE
// w: the pixels the second round traces. None past the trace list's capacity, in either
// round: which of them fit would depend on the order of the listing's atomics.
void main() {
    uint n = cut.x <= uint(TRACE_CAPACITY) && dispatch.w <= uint(TRACE_CAPACITY) ? dispatch.w - grow_first : 0u;
    grow_dispatch = uvec4(in_rows((n + uint(RESOLVE_WG) - 1u) / uint(RESOLVE_WG)), n);
}
#else
layout(r32ui, binding = KEY_IMAGE) uniform coherent uimage2DArray dense_keys;

// A sample the warp put here, surface or background (a hole is EMPTY_KEY; a traced pixel,
// hit or miss, has X_MASK for its column)
bool warped_sample(uint key) { return key != EMPTY_KEY && key_x(key) != X_MASK; }

void main() {
    uint i = list_invocation();
    if (i >= grow_first) return;
    ivec3 g = index_pixel(entries[i], ivec2(VIEW_W, VIEW_H));
    uint key = imageLoad(dense_keys, g).r;
    if (!key_traced(key)) return;   // (a ray that met nothing: background)
    for (int s = -1; s <= 1; s += 2) {
        ivec3 n = g + ivec3(s, 0, 0);
        if (n.x < 0 || n.x >= VIEW_W) continue;
        uint nk = imageLoad(dense_keys, n).r;
        if (!warped_sample(nk) || !in_front(key, nk)) continue;
        // between two such traced pixels, the one on its right lists it (once)
        uint beyond = n.x + 1 < VIEW_W ? imageLoad(dense_keys, n + ivec3(1, 0, 0)).r : EMPTY_KEY;
        if (s == 1 && key_traced(beyond) && in_front(beyond, nk)) continue;
        list_for_trace(n.x, n.y, n.z);
    }
}
#endif
