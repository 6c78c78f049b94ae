// G-buffer encodings (20 bytes per reference pixel in all):
//   depth       DEPTH_COMPONENT32F, reversed-Z window depth (0 = nothing drawn)       4 B
//               (the depth test, and what stage 2's warp reads)
//   attributes  RGBA32UI, everything the deferred shading needs in one texel read:  16 B
//     x  octahedral world-space unit normal, snorm16 x 2 (steps of 3e-5)
//     y  the diffuse texture's colour at the sample (1 where untextured), unorm 11:11:10
//     z  the part's index in the scene's material table (common_materials.glsl:
//        diffuse, specular and shininess as float32, exactly what ECVIR's uniforms hold),
//        MATERIAL_MASK of it; in a reference view, after refedges.comp (--resolve trace),
//        its two high bits say whether the pixel and its left / right neighbour are not
//        one surface (EDGE_LEFT_BIT, EDGE_RIGHT_BIT; stages/common.py)
//     w  the view depth z as float bits (linear_depth of the window depth), 0 = nothing drawn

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

uint pack_unorm_11_11_10(vec3 c) {
    uvec3 q = uvec3(round(clamp(c, 0.0, 1.0) * vec3(2047.0, 2047.0, 1023.0)));
    return q.x | (q.y << 11) | (q.z << 22);
}

vec3 unpack_unorm_11_11_10(uint v) {
    return vec3(float(v & 0x7FFu), float((v >> 11) & 0x7FFu), float(v >> 22)) / vec3(2047.0, 2047.0, 1023.0);
}

uvec4 encode_attributes(vec3 n, vec3 texture_color, int material, float z) {
    return uvec4(packSnorm2x16(encode_normal(n)), pack_unorm_11_11_10(texture_color), uint(material),
                 floatBitsToUint(z));
}

vec3 attribute_normal(uvec4 a) { return decode_normal(unpackSnorm2x16(a.x)); }
vec3 attribute_texture_color(uvec4 a) { return unpack_unorm_11_11_10(a.y); }
int attribute_material(uvec4 a) { return int(a.z & MATERIAL_MASK); }
// refedges.comp's answer for the neighbour to the right (or the left)
bool attribute_edge(uvec4 a, bool right) { return (a.z & (right ? EDGE_RIGHT_BIT : EDGE_LEFT_BIT)) != 0u; }
float attribute_z(uvec4 a) { return uintBitsToFloat(a.w); }   // 0: nothing drawn

// Reversed-Z window depth -> view-space distance along the view axis.
float linear_depth(float d, float near, float far) {
    return near * far / (d * (far - near) + near);
}

// The same for a depth-buffer texel: far where nothing was drawn (d = 0), and whether it was.
float depth_texel_z(float d, float near, float far, out bool drawn) {
    drawn = d > 0.0;
    return drawn ? linear_depth(d, near, far) : far;
}
