// Reading a dense target view (stage 2's output): which reference samples a dense pixel
// shows, and with what weights. Shared by every method that warps references (HRT's
// deferred shading in common_deferred.glsl; colour DIBR mixes colours instead).
//
// A pixel shows the mix of two reference samples A and B, A * (1 - t) + B * t:
// - a filled hole (link != 0): A from its key, B from the partner pixel its link names,
//   weighted as seed Eq. 5 (HOLE_LINKS 0: there are none, --resolve trace);
// - a reached pixel: A is the reference sample whose warped centre fell in this pixel,
//   B its neighbour in the reference row on the side of this pixel's centre, weighted
//   by the sub-pixel distance, when both lie on one surface (1-D resampling along the
//   row; rows map onto rows exactly, so this is the whole reconstruction).
// - a traced pixel (--resolve trace, common_trace.glsl): A is its own traced sample, t = 0.
// EMPTY_KEY (a row nothing reached) decodes as background.
//
// In three steps, so that each method reads its reference samples once (HRT: one
// attribute texel that holds the depth too; DIBR: depth and colour):
//   DenseKeys k = dense_keys_at(view, px);              A, and B where the pixel is a hole
//   DensePartner b = dense_partner(k, view, px, za);    B given A's view depth
//   DenseLookup q = dense_weights(k, b, za, zb, b_drawn);
// Branch-free on purpose: llvmpipe runs a rarely-taken branch holding texture fetches
// slower than the fetches themselves. The reference and view sizes are defines (REF_W,
// REF_H, VIEW_W, VIEW_H: stages/shade.py): llvmpipe divides by a constant with multiplies,
// by a uniform one lane at a time (the knot's shading at the seed rig: 1,619 -> 1,510 ms).
#include "common_keys.glsl"
#include "common_trace.glsl"
#include "common_gbuffer.glsl"
#include "common_camera.glsl"

uniform usampler2DArray dense_keys;
uniform usampler2DArray dense_links;
uniform ivec2 view_size;
uniform int ref_view[N_REFS];      // camera index of each reference
uniform float px_per_unit;         // W / w_zpp

struct DenseKeys {
    bool bg;          // the background shows here
    bool hole;        // a filled hole: B is the link's partner
    bool traced;      // a traced sample (its link is its slot): B = A
    ivec3 a;          // (x, y, reference) of sample A
    ivec3 b_hole;     // ... of B for a hole
    float t_hole;     // B's weight for a hole
};

struct DensePartner {
    ivec3 b;          // (x, y, reference) of sample B
    bool in_row;      // B is a real neighbour (not clamped at the row's end)
    float delta;      // this pixel's centre - A's warped centre, in pixels (reached pixels)
};

struct DenseLookup {
    bool bg;
    ivec3 a;
    ivec3 b;
    float t;          // weight of B
    float z;          // view depth of the mix
};

DenseKeys dense_keys_at(int view, ivec2 px) {
    DenseKeys k;
    uint key = texelFetch(dense_keys, ivec3(px, view), 0).r;
    uint link = texelFetch(dense_links, ivec3(px, view), 0).r;
    k.bg = key_depth(key) == DEPTH_MAX;
    k.traced = key_traced(key);
    k.a = k.traced ? traced_sample_at(link, ivec2(REF_W, REF_H)) : ivec3(min(int(key_x(key)), REF_W - 1), px.y, key_ref(key));
#if HOLE_LINKS
    k.hole = link != 0u && !k.traced;
    uint key_b = texelFetch(dense_keys, ivec3(px.x + (k.hole ? int(link) >> 16 : 0), px.y, view), 0).r;
    k.b_hole = ivec3(int(key_x(key_b)), px.y, key_ref(key_b));
    k.t_hole = float(link & 0xFFFFu) / 65535.0;
#else
    // no hole was filled along the row (HRT --resolve trace): a link is 0 or a traced
    // sample's slot, and the partner's key is never read (llvmpipe would fetch it for
    // every pixel, whatever the branch)
    k.hole = false;
    k.b_hole = k.a;
    k.t_hole = 0.0;
#endif
    return k;
}

DensePartner dense_partner(DenseKeys k, int view, ivec2 px, float za) {
    DensePartner p;
    // sub-pixel position of this pixel's centre in reference A's row
    float shift = (view_offset(view) - view_offset(ref_view[min(k.a.z, N_REFS - 1)])) * parallax(za) * px_per_unit;
    p.delta = (float(px.x) + 0.5 - shift) - (float(k.a.x - ref_guard) + 0.5);
    int xb = k.hole ? k.b_hole.x : k.a.x + (p.delta >= 0.0 ? 1 : -1);
    p.b = k.traced ? k.a : ivec3(clamp(xb, 0, REF_W - 1), px.y, k.hole ? k.b_hole.z : k.a.z);
    p.in_row = xb == p.b.x && !k.traced;
    return p;
}

// za, zb: the view depths of A and B (far_plane where nothing was drawn).
DenseLookup dense_weights(DenseKeys k, DensePartner p, float za, float zb, bool b_drawn) {
    DenseLookup q;
    q.bg = k.bg;
    q.a = k.a;
    q.b = p.b;
    bool same = b_drawn && !k.bg && abs(za - zb) <= RESAMPLE_SAME_SURFACE * za && p.in_row;
    q.t = k.hole ? k.t_hole : (same ? min(abs(p.delta), 1.0) : 0.0);
    q.z = mix(za, zb, q.t);
    return q;
}
