// Reading a dense target view (stage 2's output): which reference samples a dense pixel
// shows, and with what weights. Shared by every method that warps references (HRT's
// deferred shading in common_deferred.glsl; colour DIBR mixes colours instead).
//
// A pixel shows the mix of two reference samples A and B, A * (1 - t) + B * t:
// - a filled hole (link != 0): A from its key, B from the partner pixel its link names,
//   weighted as seed Eq. 5;
// - a reached pixel: A is the reference sample whose warped centre fell in this pixel,
//   B its neighbour in the reference row on the side of this pixel's centre, weighted
//   by the sub-pixel distance, when both lie on one surface (1-D resampling along the
//   row; rows map onto rows exactly, so this is the whole reconstruction).
// EMPTY_KEY (a row nothing reached) decodes as background.
// Branch-free on purpose: llvmpipe runs a rarely-taken branch holding texture fetches
// slower than the fetches themselves.
#include "common_keys.glsl"
#include "common_gbuffer.glsl"
#include "common_camera.glsl"

uniform usampler2DArray dense_keys;
uniform usampler2DArray dense_links;
uniform sampler2DArray ref_depth;
uniform ivec2 view_size;
uniform int ref_view[N_REFS];      // camera index of each reference
uniform float px_per_unit;         // W / w_zpp

struct DenseLookup {
    bool bg;          // the background shows here
    ivec3 a;          // (x, y, reference) of sample A
    ivec3 b;          // ... of sample B
    float t;          // weight of B
    float z;          // view depth of the mix
};

float ref_z(ivec3 at) {
    float d = texelFetch(ref_depth, at, 0).r;
    return d > 0.0 ? linear_depth(d, near_plane, far_plane) : far_plane;
}

DenseLookup dense_lookup(int view, ivec2 px) {
    DenseLookup q;
    uint key = texelFetch(dense_keys, ivec3(px, view), 0).r;
    uint link = texelFetch(dense_links, ivec3(px, view), 0).r;
    q.bg = key_depth(key) == DEPTH_MAX;
    q.a = ivec3(min(int(key_x(key)), ref_size.x - 1), px.y, key_ref(key));
    float za = ref_z(q.a);
    // sub-pixel position of this pixel's centre in reference A's row
    float shift = (view_offset(view) - view_offset(ref_view[q.a.z])) * (1.0 - zero_parallax / za) * px_per_unit;
    float delta = (float(px.x) + 0.5 - shift) - (float(q.a.x - ref_guard) + 0.5);
    bool hole = link != 0u;
    uint key_b = texelFetch(dense_keys, ivec3(px.x + (int(link) >> 16), px.y, view), 0).r;
    int xb = hole ? int(key_x(key_b)) : q.a.x + (delta >= 0.0 ? 1 : -1);
    q.b = ivec3(clamp(xb, 0, ref_size.x - 1), px.y, hole ? key_ref(key_b) : q.a.z);
    float db = texelFetch(ref_depth, q.b, 0).r;
    bool b_drawn = db > 0.0;
    float zb = b_drawn ? linear_depth(db, near_plane, far_plane) : far_plane;
    bool same = b_drawn && !q.bg && abs(za - zb) <= RESAMPLE_SAME_SURFACE * za && xb == q.b.x;
    q.t = hole ? float(link & 0xFFFFu) / 65535.0 : (same ? min(abs(delta), 1.0) : 0.0);
    q.z = mix(za, zb, q.t);
    return q;
}
