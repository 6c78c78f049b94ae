// Reading a dense target view (stages 2-3): a pixel's key names the reference
// pixel whose G-buffer sample it shows; a filled hole's link names the partner
// whose attributes are interpolated with it before shading.
#include "common_keys.glsl"
#include "common_gbuffer.glsl"
#include "common_camera.glsl"
#include "common_shading.glsl"

uniform usampler2DArray dense_keys;
uniform usampler2DArray dense_links;
uniform sampler2DArray ref_depth;
uniform sampler2DArray ref_normal;
uniform usampler2DArray ref_material;
layout(std430, binding = REF_OF_RANK_BUFFER) readonly buffer RefOfRank { uint ref_of_rank[]; };  // [view * N_REFS + rank]
uniform ivec2 view_size;
uniform vec3 background;
uniform int ref_view[N_REFS];      // camera index of each reference
uniform float px_per_unit;         // W / w_zpp

struct Sample {
    bool bg;
    float z;
    vec3 n;
    vec3 kd;
    vec3 ks;
    float shininess;
};

// The G-buffer sample of reference `ref` at column x of row y.
Sample fetch_ref(int ref, int x, int y) {
    Sample s;
    ivec3 at = ivec3(clamp(x, 0, view_size.x - 1), y, ref);
    s.bg = texelFetch(ref_depth, at, 0).r <= 0.0;
    s.z = linear_depth(texelFetch(ref_depth, at, 0).r, near_plane, far_plane);
    s.n = decode_normal(texelFetch(ref_normal, at, 0).rg);
    decode_material(texelFetch(ref_material, at, 0).rg, s.kd, s.ks, s.shininess);
    return s;
}

int key_ref(uint key, int view) {
    return int(ref_of_rank[view * N_REFS + int(key_rank(key))]);
}

Sample mix_samples(Sample a, Sample b, float t) {
    Sample s;
    s.bg = false;
    s.z = mix(a.z, b.z, t);
    s.n = safe_normalize(mix(a.n, b.n, t), a.n);
    s.kd = mix(a.kd, b.kd, t);
    s.ks = mix(a.ks, b.ks, t);
    s.shininess = mix(a.shininess, b.shininess, t);
    return s;
}

// The attributes a dense pixel shows, as the mix of two G-buffer samples A and B:
// - a filled hole (link != 0): A from its key, B from the partner pixel its link names,
//   weighted as seed Eq. 5;
// - a reached pixel: A is the reference sample whose warped centre fell in this pixel,
//   B its neighbour in the reference row on the side of this pixel's centre, weighted
//   by the sub-pixel distance, when both lie on one surface (1-D resampling along the
//   row; rows map onto rows exactly, so this is the whole reconstruction).
// EMPTY_KEY (a row nothing reached) decodes as background. Branch-free on purpose:
// llvmpipe runs a rarely-taken branch holding texture fetches slower than the fetch.
Sample dense_sample(int view, ivec2 px) {
    uint key = texelFetch(dense_keys, ivec3(px, view), 0).r;
    uint link = texelFetch(dense_links, ivec3(px, view), 0).r;
    int ref_a = key_ref(key, view);
    int x_a = int(key_x(key));
    Sample a = fetch_ref(ref_a, x_a, px.y);
    a.bg = key_depth(key) == DEPTH_MAX;
    // sub-pixel position of this pixel's centre in reference A's row
    float shift = (view_offset(view) - view_offset(ref_view[ref_a])) *
                  (1.0 - zero_parallax / a.z) * px_per_unit;
    float delta = (float(px.x) + 0.5 - shift) - (float(x_a) + 0.5);
    bool hole = link != 0u;
    uint key_b = texelFetch(dense_keys, ivec3(px.x + (int(link) >> 16), px.y, view), 0).r;
    int ref_b = hole ? key_ref(key_b, view) : ref_a;
    int x_b = hole ? int(key_x(key_b)) : x_a + (delta >= 0.0 ? 1 : -1);
    Sample b = fetch_ref(ref_b, x_b, px.y);
    float t = hole ? float(link & 0xFFFFu) / 65535.0 : min(abs(delta), 1.0);
    bool same = !b.bg && !a.bg && abs(a.z - b.z) <= RESAMPLE_SAME_SURFACE * a.z && x_b >= 0 && x_b < view_size.x;
    t = (hole || same) ? t : 0.0;
    Sample s = mix_samples(a, b, t);
    s.bg = a.bg;
    return s;
}

vec3 shade_dense(int view, ivec2 px) {
    Sample s = dense_sample(view, px);
    vec3 eye = view_eye(view);
    vec3 p = view_point(eye, view, vec2(px) + 0.5, vec2(view_size), s.z);
    vec3 color = blinn_phong(p, s.n, eye, s.kd, s.ks, s.shininess);
    return s.bg ? background : color;
}
