// Listing dense pixels for resolve.comp to trace (edges.comp). Listing
// writes nothing into the dense views (so edges.comp reads its neighbours' keys as the
// hole fill left them, whatever the order of invocations); resolve.comp writes each
// listed pixel's key and link.
#include "common_trace.glsl"
#include "common_pixel_index.glsl"

// dispatch: resolve.comp's workgroups x, y, z (it sizes them), and the pixels listed (may pass the capacity);
// an entry is the pixel's index in the dense views (common_pixel_index.glsl): 4 bytes, so that
// one storage block holds twice the pixels of a (view, x | y << 16) pair (llvmpipe's 128 MiB
// block: 33.5 M, where the seed rig's TRACE_SHARE asks for 23.6 M)
layout(std430, binding = TRACE_LIST_BUFFER) buffer TraceList { uvec4 dispatch; uint entries[]; };
// For a panel frame, only the pixels the panel shows (stages/shown.py) are traced: a pixel
// it never shows is passed over as if listed, so it stays a hole (shaded as background,
// never displayed) and every other pixel's decisions are what they would be.
uniform bool shown_only;
layout(binding = UNIT_SHOWN) uniform usampler2DArray shown_samples;

#include "common_trace_overflow.glsl"
// Which run of the listing this is (common_trace_overflow.glsl): TRACE_LISTING_FIRST, the
// one every frame has; TRACE_LISTING_COUNT, counting per row; TRACE_LISTING_AGAIN, listing
// the rows RESOLVE_CUT chose.
uniform int listing;

// List pixel (x, y) of view v for tracing; false (nothing written) past the capacity.
bool list_for_trace(int x, int y, int v) {
#if EDGES_OVER != EDGES_SHOWN   // (edges.comp over the shown list: every pixel is shown)
    if (shown_only && texelFetch(shown_samples, ivec3(x, y, v), 0).r == 0u) return true;
#endif
    uint row = uint(v * VIEW_H + y);
    if (listing == TRACE_LISTING_COUNT) {
        atomicAdd(row_counts[row], 1u);
        return true;
    }
    if (listing == TRACE_LISTING_AGAIN && row >= cut.y) return true;
    uint slot = atomicAdd(dispatch.w, 1u);
    if (slot >= uint(TRACE_CAPACITY)) return false;
    entries[slot] = pixel_index(ivec3(x, y, v), ivec2(VIEW_W, VIEW_H));
    return true;
}
