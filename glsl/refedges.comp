#version 430
// Stage 2b', --resolve trace, before edges.comp: for every reference pixel A, whether A
// and its neighbour B to the left, and to the right, in its row are not one surface:
// one drawn and one not, depths more than RESAMPLE_SAME_SURFACE apart, two materials, or
// normals more than CREASE_COS apart. edges.comp lists a dense pixel whose centre mixes A
// with such a B (common_dense.glsl). The test depends on A and B alone, so it is made
// here once per reference pixel (4 x 2048 x 768 at the seed rig) instead of once per
// shown dense pixel (44 M), with B's texel fetched each time (0.3 s of edges.comp's 1.1 s
// on the knot). The two answers go into the two high bits of A's attribute z
// (common_gbuffer.glsl EDGE_LEFT_BIT, EDGE_RIGHT_BIT; the material index keeps the rest).
// One invocation per reference pixel; a neighbour may be rewritten meanwhile, but only in
// those bits, which its material (attribute_material) leaves out.
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_gbuffer.glsl"

layout(rgba32ui, binding = ATTRIBUTE_IMAGE) uniform coherent uimage2DArray attributes;
uniform ivec2 ref_size;

// edges.comp's resampling edge between A and B (a nothing-drawn A with a nothing-drawn
// B is one surface: the background)
bool two_surfaces(uvec4 sa, uvec4 sb) {
    float za = attribute_z(sa), zb = attribute_z(sb);
    bool a_drawn = za > 0.0, b_drawn = zb > 0.0;
    bool edge = a_drawn != b_drawn || (a_drawn && abs(za - zb) > RESAMPLE_SAME_SURFACE * za);
    if (!edge && a_drawn) {
        edge = attribute_material(sa) != attribute_material(sb)
            || dot(attribute_normal(sa), attribute_normal(sb)) < CREASE_COS;
    }
    return edge;
}

void main() {
    ivec3 g = ivec3(gl_GlobalInvocationID);
    if (g.x >= ref_size.x || g.y >= ref_size.y) return;
    uvec4 a = imageLoad(attributes, g);
    uint bits = 0u;
    if (g.x > 0 && two_surfaces(a, imageLoad(attributes, g - ivec3(1, 0, 0)))) bits |= EDGE_LEFT_BIT;
    if (g.x + 1 < ref_size.x && two_surfaces(a, imageLoad(attributes, g + ivec3(1, 0, 0)))) bits |= EDGE_RIGHT_BIT;
    a.z = (a.z & MATERIAL_MASK) | bits;
    imageStore(attributes, g, a);
}
