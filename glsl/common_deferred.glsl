// Stage 3, HRT's deferred shading of a dense pixel: the G-buffer attributes of the
// reference samples the dense view names (common_dense.glsl) are mixed, then shaded
// with Blinn-Phong from the target view's own eye. Each of the two samples is one
// RGBA32UI texel read (common_gbuffer.glsl) and, with the row fill, one material record
// (with the trace, A's stands for both: below).
#include "common_dense.glsl"
#include "common_materials.glsl"
#include "common_shading.glsl"

uniform usampler2DArray ref_attributes;
uniform vec3 background;

float sample_z(uvec4 s) {
    float z = attribute_z(s);
    return z > 0.0 ? z : far_plane;
}

vec3 shade_dense(int view, ivec2 px) {
    DenseKeys k = dense_keys_at(view, px);
    uvec4 sa = texelFetch(ref_attributes, k.a, 0);
    float za = sample_z(sa);
    DensePartner p = dense_partner(k, view, px, za);
    uvec4 sb = texelFetch(ref_attributes, p.b, 0);
    DenseLookup q = dense_weights(k, p, za, sample_z(sb), attribute_z(sb) > 0.0);
    int ma = attribute_material(sa);
#if HOLE_LINKS
    int mb = attribute_material(sb);
    vec4 spec_a = material_specular(ma), spec_b = material_specular(mb);
    vec3 diffuse_a = material_diffuse(ma).rgb, diffuse_b = material_diffuse(mb).rgb;
#else
    // --resolve trace: a pixel whose A and B differ in material is traced (refedges.comp
    // flags the pair, edges.comp lists it), so B's material is A's wherever B counts, but
    // for a centre within SAME_CENTRE of A's (not listed; B weighs under 1e-3) and past the
    // trace list's capacity: two material fetches fewer (the knot at the seed rig: shade
    // 1,392 -> 1,316 and 1,915 -> 1,749 ms, tools/glsl_ab.py, 3-4 rounds; 1 of its 78.6 M
    // view pixels changed, by a level, now as ECVIR's)
    vec4 spec_a = material_specular(ma), spec_b = spec_a;
    vec3 diffuse_a = material_diffuse(ma).rgb, diffuse_b = diffuse_a;
#endif
    vec3 na = attribute_normal(sa);
    vec3 n = safe_normalize(mix(na, attribute_normal(sb), q.t), na);
    vec3 kd = mix(diffuse_a * attribute_texture_color(sa), diffuse_b * attribute_texture_color(sb), q.t);
    vec3 ks = mix(spec_a.rgb, spec_b.rgb, q.t);
    float shininess = mix(spec_a.a, spec_b.a, q.t);
    vec3 eye = view_eye(view);
    vec3 p_world = view_point(eye, view, vec2(px) + 0.5, vec2(view_size), q.z);
    vec3 color = blinn_phong(p_world, n, eye, kd, ks, shininess);
    return q.bg ? background : color;
}
