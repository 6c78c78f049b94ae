#version 430
// Stage 2b: the free-space test of background samples (common_freespace.glsl), after
// reproject.comp and before holefill.comp. Where the nearest reference's sample or the
// other references' best sample is background and neither bracketing reference sees the
// pixel's whole ray free, the sample is withdrawn: the nearest one's becomes UNPROVEN_KEY
// (holefill.comp treats it as a hole, and shows it only in a row with nothing else), the
// other references' becomes empty (0 in the complemented link image, reproject.comp).
// With VERIFY_FILLS (--resolve trace; stages/dense.py), so does the other bracketing
// reference's surface sample where the nearer one left the pixel empty (it fills the
// nearer one's disocclusion), tested over the stretch of the ray in front of it: the target
// may see there what neither reference saw (the knot at 170 degrees: a part of the tube in
// front of what the other reference saw behind it); the pixel is then traced. With
// WALK_SURFACES, in the views far from their nearer reference (walks_surfaces), so does
// that reference's own surface sample: withdrawn, the pixel is a hole, which is traced.
// In four steps, so that the test runs only where it can fail (llvmpipe runs every
// instruction of a pass in every lane, so an early return saves nothing: the test over
// every pixel cost the knot 1.2 s at the seed rig, though 27 M of the 32 M rays it
// walked, of 79 M pixels, ended at its first tests, which read nothing of the pixel):
// FREE_SPACE_STEP == FREE_SPACE_ROWS: one invocation per dense row finds the pixels the
//   nearer reference proves free without a walk (free_row_spans), and merges the cover
//   rectangles that reach the row (outside them no ray meets a box over the scene's
//   triangles: stages/geometry.py cover_rects) into four spans;
// FREE_SPACE_STEP == FREE_SPACE_MARK: one invocation per 32 pixels of a row (one mask
//   word, as emptyrows.comp) marks those with a background sample (or a fill to verify) outside the first
//   spans and inside the cover's, and lists each run of 8 of them (an octet) where any
//   is (the list's count cleared to 0 before);
// FREE_SPACE_STEP == FREE_SPACE_SIZE: one invocation writes the next step's indirect
//   dispatch from the count (nothing read back), and FREE_SPACE_ALL's: none, unless more
//   octets were marked than the list holds (FREE_OCTET_CAPACITY, under the GL's storage-
//   block size);
// FREE_SPACE_STEP == FREE_SPACE_PIXELS: an invocation per pixel of the listed octets, four
//   octets a workgroup (an octet is one 8-lane batch of llvmpipe's on 256-bit vectors: a
//   workgroup per listed 32-pixel word ran 2.5 lanes for each marked pixel, the knot's
//   test 0.8 s over 13.9 M lanes);
// FREE_SPACE_STEP == FREE_SPACE_ALL: past the list's capacity, the test over every pixel
//   (a pixel tested twice gets the same answer: the test reads no key).
// FREE_OCTET pixels an octet (a byte of a mask word), ROW_OCTETS a row (the last ones may
// lie past its end), GROUP_OCTETS a workgroup of FREE_SPACE_PIXELS (stages/dense.py)
const uint WORD_OCTETS = 32u / uint(FREE_OCTET);
const uint OCTET_BITS = (1u << uint(FREE_OCTET)) - 1u;
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_keys.glsl"
#include "common_gbuffer.glsl"
#include "common_camera.glsl"
#include "common_list_dispatch.glsl"

layout(std430, binding = FREE_OCTETS_BUFFER) buffer FreeOctets {
    uint octet_count;
    uint pad0, pad1, pad2;
    uvec2 octets[];   // ((v * VIEW_H + y) * ROW_OCTETS + x / FREE_OCTET, the marked pixels' bits x % FREE_OCTET)
};
layout(std430, binding = FREE_ROWS_BUFFER) buffer FreeRows { ivec4 free_rows[]; };   // [v * VIEW_H + y]: free_row_spans
// [v * COVER_BOXES + k]: x0, y0, x1, y1 (inclusive); no ray of view v outside them meets a
// surface (stages/geometry.py cover_rects: boxes over the triangles, projected)
layout(std430, binding = FREE_RECTS_BUFFER) readonly buffer FreeRects { ivec4 free_rects[]; };
// [v * VIEW_H + y]: up to four spans of the row that hold every pixel inside a rectangle,
// each first | (last + 1) << 16 (FREE_SPACE_ROWS merges them: the rectangles are read once
// a row, not once a word, where their loads, different in every lane to llvmpipe, cost the
// mark step 1 s on deep); an unused span is empty (first > last)
layout(std430, binding = FREE_COVER_BUFFER) buffer FreeCover { uvec4 free_cover[]; };

// The pixels x0 .. x0 + 31 inside the spans of a row's free_cover entry, as bits.
uint span_bits(uvec4 spans, int x0) {
    ivec4 first = ivec4(spans & 0xffffu), last = ivec4(spans >> 16u) - 1;
    ivec4 a = max(first - x0, 0), b = min(last - x0, 31);
    uint bits = 0u;
    for (int k = 0; k < 4; ++k) {
        if (a[k] > b[k]) continue;
        uint run = b[k] - a[k] == 31 ? 0xffffffffu : (1u << uint(b[k] - a[k] + 1)) - 1u;
        bits |= run << uint(a[k]);
    }
    return bits;
}

#if FREE_SPACE_STEP == FREE_SPACE_SIZE
layout(std430, binding = FREE_DISPATCH_BUFFER) writeonly buffer FreeDispatch {
    uvec4 free_dispatch;   // x, y, z: FREE_SPACE_PIXELS
    uvec4 all_dispatch;    // x, y, z: FREE_SPACE_ALL
};

void main() {
    uint listed = min(octet_count, uint(FREE_OCTET_CAPACITY));
    free_dispatch = uvec4(in_rows((listed + uint(GROUP_OCTETS) - 1u) / uint(GROUP_OCTETS)), 0u);
    all_dispatch = octet_count > uint(FREE_OCTET_CAPACITY)
        ? uvec4((VIEW_W + WG_ALL - 1) / WG_ALL, VIEW_H, N_VIEWS, 0) : uvec4(0u, 1u, 1u, 0u);
}
#else
layout(r32ui, binding = KEY_IMAGE) uniform coherent uimage2DArray dense_keys;
layout(r32ui, binding = LINK_IMAGE) uniform coherent uimage2DArray dense_links;
layout(std430, binding = REF_OF_RANK_BUFFER) readonly buffer RefOfRank { uint ref_of_rank[]; };  // [view * N_REFS + rank]
uniform sampler2DArray ref_depth;
uniform int ref_view[N_REFS];      // camera index of each reference
uniform float px_per_unit;         // W / w_zpp
uniform float far_depth;           // no surface is farther (hrtgl/stages/geometry.py farthest_depth)

#include "common_freespace.glsl"

// What the test looks at in a dense pixel: its key (the nearest reference's sample) and
// its complemented link (`ranked`, the other references' nearest sample; reproject.comp).
bool background_key(uint key) { return key != EMPTY_KEY && key_depth(key) == DEPTH_MAX; }
bool background_other(uint ranked) { return ranked != EMPTY_KEY && ranked_depth(ranked) == DEPTH_MAX; }

// The other bracketing reference's surface sample fills the pixel, which the nearer one
// left empty (its disocclusion): with VERIFY_FILLS, tested like a background sample over
// the stretch of the ray in front of it (below).
bool fills_other(uint key, uint ranked) {
    return VERIFY_FILLS != 0 && key == EMPTY_KEY && ranked != EMPTY_KEY && ranked_rank(ranked) == 1u
        && ranked_depth(ranked) != DEPTH_MAX;
}

// With WALK_SURFACES (--resolve trace; stages/dense.py), in a view that lies more than
// SURFACE_WALK_SLOPE d_h from its nearer reference, so is that reference's own surface
// sample (the key), over the stretch of the ray in front of it: with so wide a baseline
// the target sees there what neither reference saw, where it warps that sample unseen
// (the knot at 170 degrees, 16 views of 256x192: the tube's near side in front of its far
// side). In nearer views it buys less for a walk a surface pixel (how-it-works.md: deep
// at the seed rig, 61 % more a frame).
bool walks_surfaces(int v) {
    return WALK_SURFACES != 0
        && abs(view_offset(v) - view_offset(ref_view[ref_of_rank[v * N_REFS]])) > SURFACE_WALK_SLOPE * zero_parallax;
}
bool surface_walk(uint key, bool walk) { return walk && key != EMPTY_KEY && key_depth(key) != DEPTH_MAX; }

// A background sample, a fill to verify, or a surface sample to walk (walk: walks_surfaces of
// the pixel's view): the pixels the test runs on.
bool needs_test(uint key, uint ranked, bool walk) {
    return background_key(key) || background_other(ranked) || fills_other(key, ranked) || surface_walk(key, walk);
}

#if FREE_SPACE_STEP == FREE_SPACE_ROWS
void main() {
    uint row = list_invocation();
    if (row >= uint(VIEW_H * N_VIEWS)) return;
    int v = int(row) / VIEW_H, y = int(row) % VIEW_H;
    free_rows[row] = free_row_spans(v, y);
    // the rectangles' spans of this row, merged into four: one joins the first span it
    // touches, else an unused one, else the nearest (spans only grow: a pixel they hold
    // that no rectangle does is walked, as without them)
    ivec4 first = ivec4(VIEW_W), last = ivec4(-1);
    for (int k = 0; k < COVER_BOXES; ++k) {
        ivec4 r = free_rects[v * COVER_BOXES + k];
        if (y < r.y || y > r.w || r.x > r.z) continue;
        // (as 0 / 1 vectors: GLSL 4.30 has neither && nor mix on them)
        ivec4 empty = ivec4(greaterThan(first, last));
        ivec4 touch = (1 - empty) * ivec4(lessThanEqual(first, ivec4(r.z + 1))) * ivec4(lessThanEqual(ivec4(r.x - 1), last));
        ivec4 gap = max(first - r.z, r.x - last) + empty * (VIEW_W + 2);   // (an unused span is never nearest)
        int nearest = min(min(gap.x, gap.y), min(gap.z, gap.w));
        ivec4 want = any(bvec4(touch)) ? touch : any(bvec4(empty)) ? empty : ivec4(equal(gap, ivec4(nearest)));
        ivec4 pick = want * ivec4(1, 1 - want.x, (1 - want.x) * (1 - want.y), (1 - want.x) * (1 - want.y) * (1 - want.z));
        first += pick * (min(first, ivec4(r.x)) - first);
        last += pick * (max(last, ivec4(r.z)) - last);
    }
    free_cover[row] = uvec4(first) | (uvec4(last + 1) << 16u);   // (VIEW_W <= 16384: rig.py MAX_TEXTURE_SIDE)
}
#elif FREE_SPACE_STEP == FREE_SPACE_MARK
void main() {
    ivec3 g = ivec3(gl_GlobalInvocationID);
    if (g.x >= MASK_WORDS) return;
    uint row = uint(g.z * VIEW_H + g.y);
    ivec4 s = free_rows[row];   // proven: x in [s.x, s.y] and (x <= s.z or x >= s.w)
    // the word's pixels that are not proven, in three disjoint runs: x < s.x, x > s.y, and
    // s.z < x < s.w within [s.x, s.y] (loops over those alone: the proven are not loaded)
    int x0 = g.x * 32, x1 = min(x0 + 32, VIEW_W);
    ivec3 from = ivec3(x0, max(max(x0, s.y + 1), s.x), max(max(x0, s.z + 1), s.x));
    ivec3 to = ivec3(min(x1, s.x), x1, min(min(x1, s.w), s.y + 1));
    uint bits = 0u;
    uint covered = span_bits(free_cover[row], x0);   // the others: no box meets their rays
    bool walk = walks_surfaces(g.z);
    for (int k = 0; k < 3; ++k) {
        for (int x = from[k]; x < to[k]; ++x) {
            ivec3 p = ivec3(x, g.y, g.z);
            if ((covered & (1u << uint(x - x0))) != 0u && needs_test(imageLoad(dense_keys, p).r, ~imageLoad(dense_links, p).r, walk))
                bits |= 1u << uint(x - x0);
        }
    }
    if (bits == 0u) return;
    uint n = 0u;
    for (uint k = 0u; k < WORD_OCTETS; ++k) n += ((bits >> (uint(FREE_OCTET) * k)) & OCTET_BITS) != 0u ? 1u : 0u;
    uint at = atomicAdd(octet_count, n);
    for (uint k = 0u; k < WORD_OCTETS; ++k) {
        uint byte_bits = (bits >> (uint(FREE_OCTET) * k)) & OCTET_BITS;
        if (byte_bits == 0u) continue;
        if (at < uint(FREE_OCTET_CAPACITY)) octets[at] = uvec2(row * uint(ROW_OCTETS) + uint(g.x) * WORD_OCTETS + k, byte_bits);
        ++at;
    }
}
#else
void main() {
#if FREE_SPACE_STEP == FREE_SPACE_ALL
    ivec3 g = ivec3(gl_GlobalInvocationID);
    if (g.x >= VIEW_W) return;
#else
    uint e = list_workgroup() * uint(GROUP_OCTETS) + gl_LocalInvocationID.x / uint(FREE_OCTET);
    if (e >= min(octet_count, uint(FREE_OCTET_CAPACITY))) return;
    uvec2 octet = octets[e];
    uint i = gl_LocalInvocationID.x % uint(FREE_OCTET);
    if ((octet.y & (1u << i)) == 0u) return;
    uint row = octet.x / uint(ROW_OCTETS);
    ivec3 g = ivec3(int(octet.x % uint(ROW_OCTETS)) * FREE_OCTET + int(i), int(row) % VIEW_H, int(row) / VIEW_H);
#endif
    uint key = imageLoad(dense_keys, g).r;
    uint ranked = ~imageLoad(dense_links, g).r;   // complemented (reproject.comp)
    bool walk = walks_surfaces(g.z);
    if (!needs_test(key, ranked, walk)) return;
#if FREE_SPACE_STEP == FREE_SPACE_ALL
    if ((span_bits(free_cover[g.z * VIEW_H + g.y], g.x) & 1u) == 0u) return;   // as FREE_SPACE_MARK
#endif
    // a background sample: the whole ray (from t = 0, infinitely far); a fill: the stretch in
    // front of it, from VERIFY_FILL_MARGIN nearer than its depth on (what the other reference
    // sees there is its own surface, which must not count as hiding the ray); a walked
    // surface sample: likewise, from SURFACE_WALK_MARGIN nearer on
    bool verify_fill = fills_other(key, ranked);
    bool verify_surface = surface_walk(key, walk);
    float t_start = 0.0;
    if (verify_fill || verify_surface) {   // the sample's own depth, in its reference
        int r = verify_surface ? key_ref(key) : int(ref_of_rank[g.z * N_REFS + 1]);
        uint sample_key = verify_surface ? key : ranked;
        float z_sample = ref_z(r, min(int(key_x(sample_key)), ref_size.x - 1), g.y);
        t_start = zero_parallax / z_sample * (1.0 + (verify_surface ? SURFACE_WALK_MARGIN : VERIFY_FILL_MARGIN));
    }
    if (ray_seen_from(g.z, g.x, g.y, t_start)) return;
    if (verify_surface) {
        // withdrawn, with whatever the other references left: a hole, which the trace resolves
        imageStore(dense_keys, g, uvec4(EMPTY_KEY));
        imageStore(dense_links, g, uvec4(0u));
        return;
    }
    if (background_key(key)) imageStore(dense_keys, g, uvec4(UNPROVEN_KEY));
    // (a fill withdrawn leaves the pixel a hole: holefill.comp leaves it for the trace)
    if (background_other(ranked) || verify_fill) imageStore(dense_links, g, uvec4(0u));
}
#endif
#endif
