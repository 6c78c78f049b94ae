// Stage 3, HRT's deferred shading of a dense pixel: the G-buffer attributes of the
// reference samples the dense view names (common_dense.glsl) are mixed, then shaded
// with Blinn-Phong from the target view's own eye.
#include "common_dense.glsl"
#include "common_shading.glsl"

uniform sampler2DArray ref_normal;
uniform usampler2DArray ref_material;
uniform vec3 background;

struct Attributes {
    vec3 n;
    vec3 kd;
    vec3 ks;
    float shininess;
};

Attributes fetch_attributes(ivec3 at) {
    Attributes s;
    s.n = decode_normal(texelFetch(ref_normal, at, 0).rg);
    decode_material(texelFetch(ref_material, at, 0).rg, s.kd, s.ks, s.shininess);
    return s;
}

vec3 shade_dense(int view, ivec2 px) {
    DenseLookup q = dense_lookup(view, px);
    Attributes a = fetch_attributes(q.a);
    Attributes b = fetch_attributes(q.b);
    vec3 n = safe_normalize(mix(a.n, b.n, q.t), a.n);
    vec3 kd = mix(a.kd, b.kd, q.t);
    vec3 ks = mix(a.ks, b.ks, q.t);
    float shininess = mix(a.shininess, b.shininess, q.t);
    vec3 eye = view_eye(view);
    vec3 p = view_point(eye, view, vec2(px) + 0.5, vec2(view_size), q.z);
    vec3 color = blinn_phong(p, n, eye, kd, ks, shininess);
    return q.bg ? background : color;
}
