// Listing dense pixels for resolve.comp to trace (edges.comp). Listing
// writes nothing into the dense views (so edges.comp reads its neighbours' keys as the
// hole fill left them, whatever the order of invocations); resolve.comp writes each
// listed pixel's key and link.
#include "common_trace.glsl"

// dispatch: resolve.comp's workgroups x, y, z (it sizes them), and the pixels listed (may pass the capacity).
layout(std430, binding = TRACE_LIST_BUFFER) buffer TraceList { uvec4 dispatch; uvec2 entries[]; };
// For a panel frame, only the pixels the panel shows (stages/shown.py) are traced: a pixel
// it never shows is passed over as if listed, so it stays a hole (shaded as background,
// never displayed) and every other pixel's decisions are what they would be.
uniform bool shown_only;
layout(binding = UNIT_SHOWN) uniform usampler2DArray shown_samples;

// List pixel (x, y) of view v for tracing; false (nothing written) past the capacity.
bool list_for_trace(int x, int y, int v) {
#if EDGES_OVER != EDGES_SHOWN   // (edges.comp over the shown list: every pixel is shown)
    if (shown_only && texelFetch(shown_samples, ivec3(x, y, v), 0).r == 0u) return true;
#endif
    uint slot = atomicAdd(dispatch.w, 1u);
    if (slot >= uint(TRACE_CAPACITY)) return false;
    entries[slot] = uvec2(uint(v), uint(x) | (uint(y) << 16));
    return true;
}
