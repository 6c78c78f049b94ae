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

struct Sample {
    bool bg;
    float z;
    vec3 n;
    vec3 kd;
    vec3 ks;
    float shininess;
};

Sample fetch_sample(uint key, int view, int y) {
    Sample s;
    s.bg = key_depth(key) == DEPTH_MAX;
    s.z = far_plane;
    s.n = vec3(0.0, 0.0, 1.0);
    s.kd = vec3(0.0);
    s.ks = vec3(0.0);
    s.shininess = 0.0;
    if (!s.bg) {
        int ref = int(ref_of_rank[view * N_REFS + int(key_rank(key))]);
        ivec3 at = ivec3(int(key_x(key)), y, ref);
        s.z = linear_depth(texelFetch(ref_depth, at, 0).r, near_plane, far_plane);
        s.n = decode_normal(texelFetch(ref_normal, at, 0).rg);
        decode_material(texelFetch(ref_material, at, 0).rg, s.kd, s.ks, s.shininess);
    }
    return s;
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

// A reached pixel, or a hole filled by holefill.comp: its key, and where the fill
// interpolates, a link to the partner pixel with the weight (seed Eq. 5).
// EMPTY_KEY (a row nothing reached) decodes as background.
// Branch-free on purpose: llvmpipe runs a rarely-taken branch holding texture fetches
// at ~3x the cost of always fetching the partner (itself when there is no link).
Sample dense_sample(int view, ivec2 px) {
    uint link = texelFetch(dense_links, ivec3(px, view), 0).r;
    int offset = int(link) >> 16;
    float t = float(link & 0xFFFFu) / 65535.0;
    Sample s = fetch_sample(texelFetch(dense_keys, ivec3(px, view), 0).r, view, px.y);
    Sample other = fetch_sample(texelFetch(dense_keys, ivec3(px.x + offset, px.y, view), 0).r, view, px.y);
    Sample mixed = mix_samples(s, other, t);
    mixed.bg = s.bg;
    return mixed;
}

vec3 shade_dense(int view, ivec2 px) {
    Sample s = dense_sample(view, px);
    vec3 eye = view_eye(view);
    vec3 p = view_point(eye, view, vec2(px) + 0.5, vec2(view_size), s.z);
    vec3 color = blinn_phong(p, s.n, eye, s.kd, s.ks, s.shininess);
    return s.bg ? background : color;
}
