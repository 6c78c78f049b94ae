#version 430
// Stage 2b', --resolve trace: the pixels to trace. Every hole the hole fill left (EMPTY_KEY:
// no reference sample stands for it), and silhouettes. A reached dense pixel shows reference sample A
// mixed with A's neighbour B in the reference row on the side of the pixel's centre
// (common_dense.glsl). Where A and B are not one surface (a depth step, or one of them
// is background) the pixel's centre lies between two surfaces in the reference's
// sampling, so which one it shows depends on where the edge runs inside the reference
// pixel: a forward warp can be a pixel off there, the silhouette error of every view
// synthesis. Such a pixel is listed for resolve.comp to trace. So is a pixel next to a
// silhouette in the target row: background beside a surface or a listed hole (a thin
// object whose warped samples leave a gap at its edge gets background there, which the
// reference-side test cannot see: the background sample came from far off in the row).
// A and B one surface but across a crease or a material boundary (normals more than
// CREASE_COS apart, or two materials) likewise: the pixel shows one side or the other,
// never their mix. And a sample with a surface in front of it on both sides within
// SANDWICH_REACH pixels, one surface (CRACK_SURFACE): the target may see that surface
// across (a gap in it that two references fill from different sides with what lies
// behind), or a real gap: the trace tells which. And, cheapest first, a sample beside a
// listed hole, and either pixel of a depth step in the target row (below, where they are
// tested).
// Rows map onto rows (horizontal parallax), so only steps along the row matter. One
// invocation per pixel (EDGES_OVER == EDGES_ALL), or, for a panel frame, per pixel of the
// shown list (EDGES_OVER == EDGES_SHOWN: shown.comp's (v * H + y) * W + x; the pixels the
// panel never shows would be passed over when listed, so their tests are skipped, and
// llvmpipe saves only what a pass never runs); it reads the keys as the hole fill left
// them (listing writes nothing into the dense views). Over the shown list, it also flags
// the surface blocks (SURFACE_BLOCK entries, common_shown_list.glsl) where one of its
// pixels will show a surface (a reached one, or one it lists for the trace): the two-pass
// shading shades those blocks alone.
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_camera.glsl"
#include "common_gbuffer.glsl"
#include "common_keys.glsl"

layout(r32ui, binding = KEY_IMAGE) uniform coherent uimage2DArray dense_keys;
#include "common_trace_list.glsl"

uniform usampler2DArray ref_attributes;
uniform int ref_view[N_REFS];      // camera index of each reference
uniform float px_per_unit;         // W / w_zpp

// A reference sample's view depth, from its attribute texel (the depth the shading warps
// with): far_plane where nothing was drawn.
float sample_z(uvec4 s, out bool drawn) {
    float z = attribute_z(s);
    drawn = z > 0.0;
    return drawn ? z : far_plane;
}

#if UNSEEN_TEST
#include "common_ray_box.glsl"

// Boxes over the scene that some ray of a view may meet where neither reference that
// brackets it has that stretch of the ray in its frame (stages/resolve.py unseen_boxes):
// per view UNSEEN_STRIDE texels, the first (boxes listed, the pair's offsets D in target
// pixels), then each box's low and high world corners (only in the variant built for the
// frames where some view lists one: UNSEEN_TEST).
layout(binding = UNIT_UNSEEN_BOXES) uniform samplerBuffer unseen_boxes;   // (moderngl sets no samplerBuffer uniform)

// Past which t = d_h / z (nearer) pixel x's ray leaves the frame of the reference at offset
// D: its point at t lies at column u = x + 0.5 - D + D t, the frame holds [-g, W + g)
// (common_freespace.glsl's u; stages/resolve.py frame_exit).
float frame_exit(float x, float D) {
    float u_inf = x + 0.5 - D;
    if (D == 0.0) return FREE_INF;   // (the view is the reference's: the ray never leaves its frame)
    return ((D > 0.0 ? float(VIEW_W + ref_guard) : -float(ref_guard)) - u_inf) / D;
}

// Might the ray of pixel g, in front of its sample at view depth z_sample, meet something
// no reference vouches for? For a surface sample, where neither bracketing reference had
// that stretch of the ray in its frame (in the other's frame, what hides the sample would
// show there: the pair would disagree); for a background one (bg), where the nearer one had
// not: the free-space test proves the stretch nearer than all that reference sees in the row
// free without a walk, which holds inside its frame only (the other reference may see that
// stretch only from behind: the side of a pole beside the cameras). (A box of unseen_boxes
// that the ray's stretch from the near plane to there, or to UNSEEN_MARGIN in front of the
// sample, meets.) Such a sample may be hidden by what no reference saw: a sphere beside the
// cameras, a pole in rows where the references see nothing at all.
bool meets_unseen_box(ivec3 g, float z_sample, bool bg) {
    int base = g.z * UNSEEN_STRIDE;
    vec4 head = texelFetch(unseen_boxes, base);
    int count = int(head.x);
    if (count == 0) return false;
    float t_near = frame_exit(float(g.x), head.y);
    float t_pair = bg ? t_near : max(t_near, frame_exit(float(g.x), head.z));
    float z_end = min(t_pair > 0.0 ? zero_parallax / t_pair : FREE_INF, z_sample * (1.0 - UNSEEN_MARGIN));
    if (z_end <= near_plane) return false;
    vec3 o = view_eye(g.z);
    vec3 d = view_point(vec3(0.0), g.z, vec2(g.xy) + 0.5, vec2(VIEW_W, VIEW_H), 1.0);   // t: the view depth
    vec3 inv = ray_inverse(d);
    for (int k = 0; k < count; ++k) {
        vec3 lo = texelFetch(unseen_boxes, base + 1 + 2 * k).xyz, hi = texelFetch(unseen_boxes, base + 2 + 2 * k).xyz;
        if (box_entry(lo, hi, o, inv, near_plane, z_end) != MISS) return true;
    }
    return false;
}
#endif

// The nearest sample within SANDWICH_REACH pixels on side step (+-1) that is in front of
// key, EMPTY_KEY where none is (listed holes are passed over); ``next``: the neighbour
// on that side, loaded already (the pixel itself at the row's end).
uint front_within(ivec3 g, int step, uint key, uint next) {
    // every key within reach is loaded (a loop of constant bounds, unrolled, no break),
    // those past the row's end count as none: llvmpipe ran the loop that stopped at the
    // first one found slower than all the loads (knot at the seed rig, tools/glsl_ab.py,
    // three runs of 4-7 rounds: this pass 833 -> 450, 766 -> 688, 723 -> 514 ms, panel identical)
    uint found = EMPTY_KEY;
    for (int d = SANDWICH_REACH; d >= 2; --d) {
        int x = g.x + step * d;
        bool inside = x >= 0 && x < VIEW_W;
        uint k = imageLoad(dense_keys, ivec3(clamp(x, 0, VIEW_W - 1), g.y, g.z)).r;
        found = inside && in_front(k, key) ? k : found;
    }
    return in_front(next, key) ? next : found;
}

// The neighbour in the target row is another surface: a depth step between two dense
// pixels (traced neighbours, whose sample is exact, do not count).
bool step_to(uint key, uint neighbour) {
    return neighbour != EMPTY_KEY && key_x(neighbour) != X_MASK
        && (in_front(neighbour, key) || behind(neighbour, key));
}

#if EDGES_OVER == EDGES_SHOWN
#include "common_shown_list.glsl"
#endif

// Does pixel g need tracing? (one call of list_for_trace, below: each call is inlined,
// and llvmpipe runs every copy in every lane)
bool needs_trace(ivec3 g, uint key) {
    // a hole (holefill.comp leaves it EMPTY_KEY): no reference sample stands for it
    if (key == EMPTY_KEY) return true;
    // (the hole fill leaves no unproven sample, X_MASK, in the keys: this guards the attribute
    // fetch below. The links are not read: with --resolve trace the hole fill leaves a link in
    // a hole alone; not loading it saved 478 -> 417 ms at the seed rig, knot, tools/glsl_ab.py, 5 rounds.)
    if (key_x(key) == X_MASK) return false;
    int ref = key_ref(key);
    ivec3 a = ivec3(min(int(key_x(key)), ref_size.x - 1), g.y, ref);
    bool a_drawn;
    uvec4 sa = texelFetch(ref_attributes, a, 0);
    float za = sample_z(sa, a_drawn);
    // where this pixel's centre lies in A's row (nothing drawn moves as if infinitely far)
    float factor = a_drawn ? parallax(za) * px_per_unit : px_per_unit;
    float offset = view_offset(g.z) - view_offset(ref_view[ref]);   // 0: the reference's own camera
    float shift = offset * factor;
    float delta = (float(g.x) + 0.5 - shift) - (float(a.x - ref_guard) + 0.5);
    bool bg = key_depth(key) == DEPTH_MAX;
    // a centre on its sample's centre shows what that reference rasterized there: exact,
    // nothing to trace, for a surface sample (the target's ray meets the reference's at the
    // surface point) or from the reference's own camera (its own view, or any view at a zero
    // viewing angle: the same ray). Not for a background sample elsewhere:
    // the two rays meet only at infinity, and the target's may still cross a sliver at a
    // silhouette that the reference's passed beside (the knot at 30 degrees, 16 views of
    // 256x192, where the background moves a whole number of pixels from view to view: a few
    // such pixels in every new view, shown as background, 47-63 dB)
    if (abs(delta) <= SAME_CENTRE && (!bg || offset == 0.0)) return false;
#if UNSEEN_TEST
    // something no reference had in its frame may lie in front of the sample (compiled in only
    // for the frames where some view lists a box: stages/resolve.py edges_program)
    if (meets_unseen_box(g, za, bg)) return true;
#endif
    uint left = g.x > 0 ? imageLoad(dense_keys, g - ivec3(1, 0, 0)).r : key;
    uint right = g.x + 1 < VIEW_W ? imageLoad(dense_keys, g + ivec3(1, 0, 0)).r : key;
    // EMPTY_KEY (a listed hole) counts as a surface; UNPROVEN_KEY as background
    bool left_bg = key_depth(left) == DEPTH_MAX && left != EMPTY_KEY;
    bool right_bg = key_depth(right) == DEPTH_MAX && right != EMPTY_KEY;
    if (bg != left_bg || bg != right_bg) {
        return true;
    }
    // a sample at the rim of a listed hole: what the hole holds, no reference saw, and it
    // may be in front (a thin pole that only the target sees, with the wall showing through
    // between its traced pixels); and a sample of another reference than the nearest, at the
    // rim of the nearest one's disocclusion, saw this surface from farther off, where its
    // silhouette runs elsewhere: whether this pixel's centre still meets it, the trace tells
    if (left == EMPTY_KEY || right == EMPTY_KEY) {
        return true;
    }
    // a depth step in the target row: the silhouette between the two pixels lies where the
    // references saw it, moved by the warp, whose sub-pixel error at an edge (and, between
    // two references, their different silhouettes) can put either pixel on the wrong side
    if (step_to(key, left) || step_to(key, right)) {
        return true;
    }
    uint lf = front_within(g, -1, key, left);
    uint rf = front_within(g, 1, key, right);
    if (lf != EMPTY_KEY && rf != EMPTY_KEY && abs(int(key_depth(lf)) - int(key_depth(rf))) <= CRACK_SURFACE_BINS) {
        return true;
    }
    // A and its neighbour B on the side of the centre are not one surface (refedges.comp;
    // none past the row's end)
    return attribute_edge(sa, delta >= 0.0);
}

#if EDGES_OVER == EDGES_SHOWN
void main() {
    uint i = list_invocation();
    if (i >= shown_count) return;
    ivec3 g = index_pixel(shown_entry_at(i), ivec2(VIEW_W, VIEW_H));
    uint key = imageLoad(dense_keys, g).r;
    bool trace = needs_trace(g, key);
    if (trace) list_for_trace(g.x, g.y, g.z);
    // what the trace finds, or a reached surface, shows here (the rest shows the background)
    if (trace || key_depth(key) != DEPTH_MAX) surface_flags[i / uint(SURFACE_BLOCK)] = 1u;
}
#else
void main() {
    ivec3 g = ivec3(gl_GlobalInvocationID);
    if (g.x >= VIEW_W) return;
    if (needs_trace(g, imageLoad(dense_keys, g).r)) list_for_trace(g.x, g.y, g.z);
}
#endif
