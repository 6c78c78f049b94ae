// G-buffer encodings (16 bytes per reference pixel in all):
//   depth     DEPTH_COMPONENT32F, reversed-Z window depth (0 = nothing drawn)   4 B
//   normal    RG16F, octahedral world-space unit normal                          4 B
//   material  RG32UI: x = diffuse.rgb + specular.r (unorm8 each),
//                     y = specular.gb (unorm8 each) + shininess (float16)      8 B

#include "common_math.glsl"

vec2 oct_wrap(vec2 v) {
    return (1.0 - abs(v.yx)) * vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0);
}

vec2 encode_normal(vec3 n) {
    n /= (abs(n.x) + abs(n.y) + abs(n.z));
    return n.z >= 0.0 ? n.xy : oct_wrap(n.xy);
}

vec3 decode_normal(vec2 e) {
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    float t = max(-n.z, 0.0);
    n.x += n.x >= 0.0 ? -t : t;
    n.y += n.y >= 0.0 ? -t : t;
    return safe_normalize(n, vec3(0.0, 0.0, 1.0));
}

uvec2 encode_material(vec3 kd, vec3 ks, float shininess) {
    uint x = packUnorm4x8(vec4(kd, ks.r));
    uint gb = packUnorm4x8(vec4(ks.g, ks.b, 0.0, 0.0)) & 0xFFFFu;
    return uvec2(x, gb | (packHalf2x16(vec2(shininess, 0.0)) << 16));
}

void decode_material(uvec2 m, out vec3 kd, out vec3 ks, out float shininess) {
    vec4 a = unpackUnorm4x8(m.x);
    vec4 b = unpackUnorm4x8(m.y & 0xFFFFu);
    kd = a.rgb;
    ks = vec3(a.a, b.r, b.g);
    shininess = unpackHalf2x16(m.y >> 16).x;
}

// Reversed-Z window depth -> view-space distance along the view axis.
float linear_depth(float d, float near, float far) {
    return near * far / (d * (far - near) + near);
}
