// Listing dense pixels for resolve.comp to trace (holefill.comp, edges.comp). Listing
// writes nothing into the dense views (so edges.comp reads its neighbours' keys as the
// hole fill left them, whatever the order of invocations); resolve.comp writes each
// listed pixel's key and link.
#include "common_trace.glsl"

// dispatch: resolve.comp's workgroups x, y, z, and the pixels listed (may pass the capacity).
layout(std430, binding = TRACE_LIST_BUFFER) buffer TraceList { uvec4 dispatch; uvec2 entries[]; };

// List pixel (x, y) of view v for tracing; false (nothing written) past the capacity.
bool list_for_trace(int x, int y, int v) {
    uint slot = atomicAdd(dispatch.w, 1u);
    if (slot >= uint(TRACE_CAPACITY)) return false;
    if (slot % uint(RESOLVE_WG) == 0u) atomicAdd(dispatch.x, 1u);
    entries[slot] = uvec2(uint(v), uint(x) | (uint(y) << 16));
    return true;
}
