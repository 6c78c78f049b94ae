#version 430
// Stage 2b: hole filling. A pixel no reference reached (a hole) takes the key of a
// reached neighbour in its row and, where the fill interpolates, a link to the other
// neighbour with the weight of seed Eq. 5: V = (d_r V_l + d_l V_r) / (d_l + d_r),
// applied to the G-buffer attributes when the pixel is shaded (common_dense.glsl).
// FILL_MODE == FILL_LINEAR: interpolate between the nearest reached pixels left and
//   right (a hole next to the background takes the nearer side).
// FILL_MODE == FILL_BACKGROUND: depth-aware (OpenDIBR / RVS style): a hole between two
//   surfaces at different depths is disoccluded background and takes the farther side;
//   between two pixels of one surface it interpolates as above.
// One invocation per (row, view), one pass over the row; 8 bytes per dense pixel:
// the key (r32ui) and the link (r32ui: signed offset to the partner << 16 | weight).
// On entry the link image holds the complement of the other references' best ranked key,
// 0 where none (reproject.comp: the other bracketing reference, or where the bracketing
// pair left the pixel empty, the farther ones; farwarp.comp), less the background samples
// freespace.comp could not prove (the nearest reference's become UNPROVEN_KEY, the
// others' 0). A pixel takes the other references' sample where the target's nearest
// reference left it empty, or where that reference saw only a surface farther than theirs
// and nothing as near within 2 pixels (an occluder outside its frame; not a silhouette
// that the references place a little apart, nor a surface seen at a grazing angle). A
// reached pixel's link is 0 already unless another reference's sample was there.
// With RESOLVE_TRACE nothing is filled: every hole is left EMPTY_KEY (an unproven
// background sample too), and edges.comp lists it for tracing (one invocation per pixel;
// a fill along the row here would cost every pixel its loop: llvmpipe runs a loop's body
// in every lane at least once). Three more kinds of pixel become holes, not trusted: one
// where the bracketing pair disagree on what is in front, one that only a reference
// farther than the pair reaches, and a sample behind a stretched surface (close_stretch).
// Past the trace list's capacity, HOLEFILL_PASS == HOLEFILL_OVERFLOW (after the trace)
// gives each hole still empty the sample of a neighbour in the row (dispatched
// indirectly: resolve.comp sizes it, no workgroups where nothing overflowed, so the frame
// never waits on reading the count back).
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_keys.glsl"
// one invocation per (row, view), dispatched in rows of at most MAX_GROUPS workgroups
#include "common_list_dispatch.glsl"

layout(r32ui, binding = KEY_IMAGE) uniform coherent uimage2DArray dense_keys;
layout(r32ui, binding = LINK_IMAGE) uniform coherent uimage2DArray dense_links;
layout(std430, binding = STATS_BUFFER) buffer Stats { uint holes; uint unfilled; };
layout(std430, binding = REF_OF_RANK_BUFFER) readonly buffer RefOfRank { uint ref_of_rank[]; };  // [view * N_REFS + rank]

// Does the nearest reference show something at most as far as depth bin dbin here?
bool as_near(uint key, uint dbin) {
    return key != EMPTY_KEY && int(key_depth(key)) <= int(dbin) + SAME_SURFACE_BINS;
}

// A crack: where a surface is stretched between the nearest reference and the target,
// some pixels get no sample of it, or only one from behind it (the background next to
// its silhouette shifts farther, into the stretched surface). Such a pixel has one
// surface in front of it on both sides (the closer of the two pixels on each side that
// is), and that surface covers more target pixels there than it had reference pixels
// (so nothing of it could land here; a real gap in it would). It is a hole for the
// row fill. b2, b1 / a1, a2: the nearest reference's keys 2, 1 pixels before / after;
// the two sides are one surface within CRACK_SURFACE (looser than SAME_SURFACE: a
// slanted surface changes depth quickly from pixel to pixel).
bool is_crack(uint key, uint b2, uint b1, uint a1, uint a2) {
    int dl = in_front(b1, key) ? 1 : 2;
    int dr = in_front(a1, key) ? 1 : 2;
    uint left = dl == 1 ? b1 : b2;
    uint right = dr == 1 ? a1 : a2;
    return in_front(left, key) && in_front(right, key)
        && abs(int(key_depth(left)) - int(key_depth(right))) <= CRACK_SURFACE_BINS
        && int(key_x(right)) - int(key_x(left)) < dl + dr;
}

uint make_link(int offset, float t) {
    return (uint(offset) << 16) | uint(clamp(round(t * 65535.0), 1.0, 65534.0));
}

// A stretched surface: one the target sees at a more grazing angle than its reference
// did (the side of a box turning towards it) covers more target pixels than it had
// reference pixels, so its samples land several pixels apart, and between them the
// samples of whatever the reference saw beside it, farther off, show through. Two
// samples of one reference that were neighbours in its row, one surface (CRACK_SURFACE),
// landing x1 < x2 apart: every pixel between them lies on that surface, so a sample
// there that is behind it is wrong. Such pixels are traced (RESOLVE_TRACE) or take the
// surface interpolated between the two (Eq. 5), like a hole. (is_crack does the same
// for gaps of up to 2 pixels, on the nearest reference's samples as they land.)
bool one_stretch(uint a, uint b) {
    return key_depth(a) != DEPTH_MAX && key_depth(b) != DEPTH_MAX && key_ref(a) == key_ref(b)
        && abs(int(key_x(a)) - int(key_x(b))) == 1
        && abs(int(key_depth(a)) - int(key_depth(b))) <= CRACK_SURFACE_BINS;
}

// The key at (x, y, v), an unproven background sample as EMPTY_KEY (``was_unproven``).
uint load_key(int x, int y, int v, out bool was_unproven) {
    uint key = imageLoad(dense_keys, ivec3(x, y, v)).r;
    was_unproven = key == UNPROVEN_KEY;
    return was_unproven ? EMPTY_KEY : key;
}

void fill_run(int y, int v, int start, int end, int left, int right) {
    // pixels start .. end-1 are holes; left / right: the reached pixels around them, or -1
    uint kl = left >= 0 ? imageLoad(dense_keys, ivec3(left, y, v)).r : EMPTY_KEY;
    uint kr = right >= 0 ? imageLoad(dense_keys, ivec3(right, y, v)).r : EMPTY_KEY;
    bool bl = key_depth(kl) == DEPTH_MAX;   // background (or no pixel at all)
    bool br = key_depth(kr) == DEPTH_MAX;
    bool interpolate = left >= 0 && right >= 0 && !bl && !br;
#if FILL_MODE == FILL_BACKGROUND
    bool same_surface = abs(int(key_depth(kl)) - int(key_depth(kr))) <= SAME_SURFACE_BINS;
    interpolate = interpolate && same_surface;
    uint farther = key_depth(kl) >= key_depth(kr) ? kl : kr;
#endif
    for (int x = start; x < end; ++x) {
        uint key;
        uint link = 0u;
        int dl = x - left;
        int dr = right - x;
        if (left < 0) {
            key = kr;
        } else if (right < 0) {
            key = kl;
        } else if (interpolate) {
            key = kl;
            link = make_link(right - x, float(dl) / float(dl + dr));
        } else {
#if FILL_MODE == FILL_BACKGROUND
            key = (bl || br) ? (bl ? kl : kr) : farther;
#else
            key = dl <= dr ? kl : kr;
#endif
        }
        imageStore(dense_keys, ivec3(x, y, v), uvec4(key));
        imageStore(dense_links, ivec3(x, y, v), uvec4(link));
    }
}

void close_stretch(int y, int v, int x1, int x2, uint k1, uint k2) {
    uint far_end = key_depth(k1) >= key_depth(k2) ? k1 : k2;
    for (int x = x1 + 1; x < x2; ++x) {
        if (!behind(imageLoad(dense_keys, ivec3(x, y, v)).r, far_end)) continue;
#if RESOLVE_MODE == RESOLVE_TRACE
        imageStore(dense_keys, ivec3(x, y, v), uvec4(EMPTY_KEY));   // a hole, for edges.comp to list
        imageStore(dense_links, ivec3(x, y, v), uvec4(0u));
#else
        imageStore(dense_keys, ivec3(x, y, v), uvec4(k1));
        imageStore(dense_links, ivec3(x, y, v), uvec4(make_link(x2 - x, float(x - x1) / float(x2 - x1))));
#endif
    }
}

#if HOLEFILL_PASS == HOLEFILL_OVERFLOW
// Past the trace list's capacity (RESOLVE_TRACE, after resolve.comp): a hole the trace
// never reached takes the key and link of a pixel with a sample in its row, as the row
// held them before this pass: between two of one surface the nearer (the left one at
// equal distance), between two at different depths the farther, and at a row's end the
// one there is. (The nearer one always: 16 views of 256x192, 2 references, the list held
// to 10 K entries, spheres 51.27 / 36.05 dB mean / worst, knot 46.45 / 31.42, to 80 K
// deep 67.03 / 23.30, to 100 K the city 36.86 / 21.96; the farther across depths: 52.91 /
// 37.06, 46.81 / 32.06, 67.12 / 23.96, 36.86 / 21.88.)
void main() {
    int row = int(list_invocation());
    if (row >= VIEW_H * N_VIEWS) return;
    int y = row % VIEW_H;
    int v = row / VIEW_H;
    int last = -1;   // the last pixel with a sample before this pass (filled ones are not)
    for (int x = 0; x < VIEW_W; ++x) {
        if (imageLoad(dense_keys, ivec3(x, y, v)).r != EMPTY_KEY) {
            last = x;
            continue;
        }
        int next = x + 1;   // pixels ahead are as the row held them
        while (next < VIEW_W && imageLoad(dense_keys, ivec3(next, y, v)).r == EMPTY_KEY) ++next;
        int from;
        if (last < 0 || next >= VIEW_W) {
            from = last < 0 ? next : last;
        } else {
            // between two surfaces at different depths the hole is a disocclusion: what
            // shows there is what lies behind, the farther side (FILL_BACKGROUND's rule);
            // within one surface, the nearer pixel
            uint kl = imageLoad(dense_keys, ivec3(last, y, v)).r, kr = imageLoad(dense_keys, ivec3(next, y, v)).r;
            bool one_surface = abs(int(key_depth(kl)) - int(key_depth(kr))) <= SAME_SURFACE_BINS;
            from = one_surface ? (x - last <= next - x ? last : next) : (key_depth(kl) >= key_depth(kr) ? last : next);
        }
        if (from >= VIEW_W) break;   // nothing in the row has a sample
        imageStore(dense_keys, ivec3(x, y, v), imageLoad(dense_keys, ivec3(from, y, v)));
        imageStore(dense_links, ivec3(x, y, v), imageLoad(dense_links, ivec3(from, y, v)));
    }
}
#else
void main() {
    int row = int(list_invocation());
    if (row >= VIEW_H * N_VIEWS) return;
    int y = row % VIEW_H;
    int v = row / VIEW_H;
    int left = -1;
    uint anchor = EMPTY_KEY;   // the last sample of a surface that may be stretched (close_stretch)
    int anchor_x = -1;
    uint holes_here = 0u;
    // the nearest reference's keys at x - 2 .. x + 2, as reproject.comp and
    // freespace.comp left them (an unproven background sample counts as empty)
    uint before2 = EMPTY_KEY, before1 = EMPTY_KEY;
    bool unproven = false;   // the row holds an unproven background sample
    bool here_unproven, after1_unproven = false, after2_unproven = false;
    uint here = load_key(0, y, v, here_unproven);
    uint after1 = VIEW_W > 1 ? load_key(1, y, v, after1_unproven) : EMPTY_KEY;
    for (int x = 0; x < VIEW_W; ++x) {
        uint after2 = x + 2 < VIEW_W ? load_key(x + 2, y, v, after2_unproven) : EMPTY_KEY;
        unproven = unproven || here_unproven;
        // read before this pixel's link is written: runs are written only behind x
        uint raw = imageLoad(dense_links, ivec3(x, y, v)).r;
        uint ranked = ~raw;
        uint other = EMPTY_KEY;
        if (ranked != EMPTY_KEY) {
            uint ref = ref_of_rank[v * N_REFS + int(ranked_rank(ranked))];
            other = make_key(ranked_depth(ranked), ref, key_x(ranked));
        }
        uint key = here;
        if (here == EMPTY_KEY) {
            // another reference's sample from behind the surface would show as a speck
            key = (other != EMPTY_KEY && is_crack(other, before2, before1, after1, after2)) ? EMPTY_KEY : other;
#if RESOLVE_MODE == RESOLVE_TRACE
            // the nearer one saw background here, but could not prove the ray free: the other's
            // surface may be a silhouette of its own a little apart (rounding), or real; traced
            if (here_unproven) key = EMPTY_KEY;
#endif
        } else if (is_crack(here, before2, before1, after1, after2)) {
            key = EMPTY_KEY;
        } else if (other != EMPTY_KEY && !as_near(here, key_depth(other))) {
#if RESOLVE_MODE == RESOLVE_TRACE
            // the bracketing pair disagree on what is in front here: neither can be trusted
            // (the nearer one may see through a gap what the other sees hidden, or the other's
            // silhouette may lie a little apart): traced
            key = EMPTY_KEY;
#else
            uint d = key_depth(other);
            bool seen = as_near(before2, d) || as_near(before1, d) || as_near(after1, d) || as_near(after2, d);
            key = seen ? here : other;
#endif
        }
#if RESOLVE_MODE == RESOLVE_TRACE
        // a sample of a reference farther than the bracketing pair fills a pixel both of
        // them left empty: what it saw lies in their shared disocclusion, where the target
        // may see something in front of it that none of them saw (the far side of an
        // object between two others): traced instead
        if (key != here && key != EMPTY_KEY && ranked_rank(ranked) >= 2u) key = EMPTY_KEY;
#endif
#if RESOLVE_MODE == RESOLVE_TRACE
        // a hole is EMPTY_KEY in the image, an unproven sample's too (edges.comp lists them)
        if (key != here || here_unproven) imageStore(dense_keys, ivec3(x, y, v), uvec4(key));
#else
        if (key != here) imageStore(dense_keys, ivec3(x, y, v), uvec4(key));
#endif
        before2 = before1;
        before1 = here;
        here = after1;
        after1 = after2;
        here_unproven = after1_unproven;
        after1_unproven = after2_unproven;
        if (key != EMPTY_KEY) {
#if RESOLVE_MODE != RESOLVE_TRACE
            if (x - left > 1) fill_run(y, v, left + 1, x, left, x);
#endif
            if (raw != 0u) imageStore(dense_links, ivec3(x, y, v), uvec4(0u));
            left = x;
            if (anchor_x >= 0 && x - anchor_x > 1 && one_stretch(anchor, key)) close_stretch(y, v, anchor_x, x, anchor, key);
            // a sample behind the anchor does not replace it: it may be what shows through
            if (anchor_x < 0 || !behind(key, anchor) || x - anchor_x > STRETCH_MAX) {
                anchor = key;
                anchor_x = x;
            }
        } else {
            holes_here += 1u;
        }
    }
#if RESOLVE_MODE != RESOLVE_TRACE
    if (left < 0 && unproven) {
        // nothing but unproven background in this row: that is all the fill has to show.
        // (With the trace, these pixels are holes like any other unproven one: a row may
        // hold only what no reference saw, a pole next to the cameras, say.)
        for (int x = 0; x < VIEW_W; ++x) {
            imageStore(dense_keys, ivec3(x, y, v), uvec4(UNPROVEN_KEY));
            imageStore(dense_links, ivec3(x, y, v), uvec4(0u));
        }
        left = VIEW_W - 1;
    }
    if (left < VIEW_W - 1) fill_run(y, v, left + 1, VIEW_W, left, -1);
    if (left < 0) atomicAdd(unfilled, uint(VIEW_W));
#endif
    if (holes_here > 0u) atomicAdd(holes, holes_here);
}
#endif
