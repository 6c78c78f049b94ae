#version 430
// Stage 2c, --resolve trace: the dense pixels that no reference sample can stand for
// (holes, cracks and, with the free-space test, unproven background: holefill.comp leaves
// them empty instead of filling them along the row) and the silhouettes (edges.comp lists
// both) get a real G-buffer sample: the target
// view's own ray through the pixel centre, traced against the scene's BVHs
// (common_bvh.glsl), as a rasterizer of that view would see it. One invocation per listed
// pixel, dispatched indirectly with the listing's count, so the cost follows their number:
// RESOLVE_STEP == RESOLVE_SIZE, one invocation, writes that dispatch's size from the
// count (rows of at most MAX_GROUPS workgroups: GL's least limit of a dispatch's x size),
// and that of the overflow pass after it (holefill.comp), RESOLVE_STEP == RESOLVE_RAYS traces.
// Before them, past the capacity, RESOLVE_OVERFLOW and RESOLVE_CUT choose again which listed
// pixels are traced (common_trace_overflow.glsl). After them, resolve_grow.comp lists a
// second round and sizes its dispatch, and RESOLVE_RAYS traces it (grow_round: the entries
// past the first round's).
// The sample goes into the attribute array's layers past the references, at the pixel's
// list slot (which its link holds), so shading reads it like any other sample. A textured
// surface takes its texture colour as the rasterizer would sample it (common_hit_surface.glsl);
// on a texture past the ones the BVH binds (TEXTURES_PAST_BOUND), from the nearest reference
// that sees the hit point (same depth within RESAMPLE_SAME_SURFACE), else the texture's mean
// colour.
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_list_dispatch.glsl"
#if RESOLVE_STEP != RESOLVE_RAYS
// dispatch: x, y, z = workgroups of the trace, w = pixels listed (may pass the capacity)
layout(std430, binding = TRACE_LIST_BUFFER) buffer TraceList { uvec4 dispatch; };
#include "common_trace_overflow.glsl"
#endif
// the second round (resolve_grow.comp): its workgroups, and where its entries start (the
// first round's count, which the size step keeps)
layout(std430, binding = GROW_BUFFER) buffer Grow { uvec4 grow_dispatch; uint grow_first; };
#if RESOLVE_STEP == RESOLVE_OVERFLOW
// After edges.comp's first listing, one invocation: past the capacity, the two more runs of
// the listing that choose again what is traced (common_trace_overflow.glsl); none elsewhere.
void main() {
    cut.x = dispatch.w;
    relist_dispatch = dispatch.w > uint(TRACE_CAPACITY) ? relist_shape : uvec4(0u, 1u, 1u, 0u);
}
#elif RESOLVE_STEP == RESOLVE_CUT
// After the counting run, one invocation: the first rows whose listed pixels all fit, and
// the list emptied for the run that lists them again (nothing to do where the first
// listing fitted: the runs have no workgroups).
void main() {
    if (cut.x <= uint(TRACE_CAPACITY)) return;
    uint sum = 0u, rows = 0u;
    while (rows < uint(TRACE_ROWS) && sum + row_counts[rows] <= uint(TRACE_CAPACITY)) sum += row_counts[rows++];
    cut.y = rows;
    dispatch.w = 0u;
}
#elif RESOLVE_STEP == RESOLVE_SIZE
// the workgroups of holefill.comp's HOLEFILL_OVERFLOW pass (OVERFLOW_GROUPS of them, one
// invocation per row), none where everything the first listing listed was traced
layout(std430, binding = OVERFLOW_DISPATCH_BUFFER) writeonly buffer OverflowDispatch { uvec4 overflow_dispatch; };

void main() {
    dispatch.xyz = in_rows((min(dispatch.w, uint(TRACE_CAPACITY)) + uint(RESOLVE_WG) - 1u) / uint(RESOLVE_WG));
    overflow_dispatch = uvec4(in_rows(cut.x > uint(TRACE_CAPACITY) ? uint(OVERFLOW_GROUPS) : 0u), 0u);
    grow_first = min(dispatch.w, uint(TRACE_CAPACITY));
}
#else

#include "common_camera.glsl"
#include "common_gbuffer.glsl"
#include "common_keys.glsl"
#include "common_trace.glsl"
#include "common_bvh.glsl"
#include "common_materials.glsl"
#include "common_hit_surface.glsl"
#include "common_pixel_index.glsl"

layout(r32ui, binding = KEY_IMAGE) uniform coherent uimage2DArray dense_keys;
layout(r32ui, binding = LINK_IMAGE) uniform coherent uimage2DArray dense_links;
layout(rgba32ui, binding = ATTRIBUTE_IMAGE) uniform writeonly uimage2DArray traced_attributes;
uniform usampler2DArray ref_attributes;   // the same array: the references' layers are read
uniform int ref_view[N_REFS];              // camera index of each reference
uniform float px_per_unit;                 // W / w_zpp
uniform bool grow_round;                   // the second round: the entries resolve_grow.comp listed
// dispatch: x, y, z = workgroups of this pass (RESOLVE_SIZE), w = pixels listed (may pass the capacity)
// entries: each pixel's index in the dense views (common_pixel_index.glsl)
layout(std430, binding = TRACE_LIST_BUFFER) readonly buffer TraceList { uvec4 dispatch; uint entries[]; };
// the view size as defines: index_pixel divides by it (by a uniform, llvmpipe divides one lane at a time)
const ivec2 view_size = ivec2(VIEW_W, VIEW_H);

// The texture colour the nearest reference that sees the point at view depth z of pixel
// px (view n) holds for it; ``fallback`` where none does.
vec3 texture_color_from_references(int n, ivec2 px, float z, vec3 fallback) {
    vec3 color = fallback;
    int best = 1 << 30;
    for (int r = 0; r < N_REFS; ++r) {
        float shift = (view_offset(n) - view_offset(ref_view[r])) * parallax(z) * px_per_unit;
        int x = int(floor(float(px.x) + 0.5 - shift)) + ref_guard;
        if (x < 0 || x >= ref_size.x) continue;
        uvec4 s = texelFetch(ref_attributes, ivec3(x, px.y, r), 0);
        float zr = attribute_z(s);
        int dist = abs(ref_view[r] - n);
        if (zr > 0.0 && abs(zr - z) <= RESAMPLE_SAME_SURFACE * z && dist < best) {
            best = dist;
            color = attribute_texture_color(s);
        }
    }
    return color;
}

void main() {
    int i = int(list_invocation()) + (grow_round ? int(grow_first) : 0);
    if (i >= min(int(dispatch.w), TRACE_CAPACITY)) return;
    ivec3 g = index_pixel(entries[i], view_size);
    int view = g.z;
    ivec2 px = g.xy;
    vec3 eye = view_eye(view);
    // direction to the pixel centre's point at view depth 1: t is the view depth
    vec2 centre = vec2(px) + 0.5;
    vec3 d = view_point(vec3(0.0), view, centre, vec2(view_size), 1.0);
    Hit hit = trace_pixel(eye, d, view, centre, vec2(view_size));
    uint key = UNPROVEN_KEY;   // nothing hit: the background (decodes as such)
    if (hit.tri >= 0) {
        int material = hit_material(hit);
        vec4 sampled = hit_texture_color(hit, material, eye, d,
                                         view_point(vec3(0.0), view, centre + vec2(1.0, 0.0), vec2(view_size), 1.0),
                                         view_point(vec3(0.0), view, centre + vec2(0.0, 1.0), vec2(view_size), 1.0));
#if TEXTURES_PAST_BOUND
        vec3 tex = sampled.a > 0.0 ? sampled.rgb
                 : texture_color_from_references(view, px, hit.t, material_texture_mean(material).rgb);
#else
        // every texture is bound: a = 0 is an untextured part (llvmpipe would run the
        // references' lookup for every ray all the same, whatever the branch)
        vec3 tex = sampled.a > 0.0 ? sampled.rgb : material_texture_mean(material).rgb;
#endif
        imageStore(traced_attributes, traced_sample_at(uint(i), ref_size),
                   encode_attributes(hit_normal(hit), tex, material, hit.t));
        key = make_key(depth_bin(hit.t, near_plane, far_plane), 0u, X_MASK);
    }
    imageStore(dense_keys, ivec3(px, view), uvec4(key));
    imageStore(dense_links, ivec3(px, view), uvec4(uint(i)));   // the traced sample's slot
}
#endif
