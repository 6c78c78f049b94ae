// The scene's BVHs (hrtgl/bvh.py, uploaded by hrtgl/stages/trace.py: SceneBVH) and the
// nearest-hit traversal, shared by BRT (brt.comp) and HRT's traced pixels (resolve.comp).
//
// One BVH per motion group (the objects the turntable turns, and the others), over the
// triangles with their model matrices applied: the world ray is carried into a group's
// space by the inverse group transform, without normalizing, so the ray parameter t is
// the same in every group and, for camera rays whose direction has a forward component
// of 1, it is the view depth: hits are kept in [near, far] like the rasterizer's clipping.
// Needs common_camera.glsl (near_plane, far_plane).

struct Node {
    vec4 lo;    // xyz: bounds; w: first child (inner) or first triangle (leaf), int bits
    vec4 hi;    // xyz: bounds; w: triangle count (0 = inner node), int bits
};
struct Group {             // objects that move together (hrtgl/stages/trace.py: motion_groups)
    mat4 to_group;        // world -> the group's space (its triangles' model matrices applied)
    mat4 normal_matrix;   // group normal -> world normal (upper 3x3)
    ivec4 info;           // x: root node, y: 1 if the transform mirrors (det < 0)
};
// Measured on llvmpipe, where a divergent storage-buffer load is a per-lane loop: RGBA32F
// texel fetches were ~10 % slower in all, uniform blocks ~25 % faster but capped at 64 KiB.
layout(std430, binding = BVH_NODE_BUFFER) readonly buffer Nodes { Node nodes[]; };
layout(std430, binding = BVH_TRIANGLE_BUFFER) readonly buffer Triangles { vec4 triangles[]; };  // v0, e1, e2
layout(std430, binding = BVH_NORMAL_BUFFER) readonly buffer Normals { vec4 normals[]; };        // n0 (w: object), n1, n2
vec4 node_lo(int i) { return nodes[i].lo; }
vec4 node_hi(int i) { return nodes[i].hi; }
vec4 triangle(int i) { return triangles[i]; }
vec4 normal_at(int i) { return normals[i]; }
layout(std430, binding = BRT_GROUP_BUFFER) readonly buffer Groups { Group groups[]; };

const float MISS = 3.0e38;   // box_entry of a box the ray misses


struct Hit {
    float t;
    int tri;      // leaf slot in the triangle buffers, -1: nothing hit
    int group;
    vec2 uv;      // barycentric weights of vertices 1 and 2
    bool front;   // the ray sees the side a rasterizer calls front-facing
};

// Entry distance of the ray into a box, or a miss (> t_far).
float box_entry(vec3 lo, vec3 hi, vec3 o, vec3 inv, float t_near, float t_far) {
    vec3 t0 = (lo - o) * inv;
    vec3 t1 = (hi - o) * inv;
    vec3 tmin = min(t0, t1);
    vec3 tmax = max(t0, t1);
    float tn = max(max(tmin.x, tmin.y), max(tmin.z, t_near));
    float tf = min(min(tmax.x, tmax.y), min(tmax.z, t_far));
    return tn <= tf ? tn : MISS;
}

// Moller-Trumbore: where the ray o + t d meets the plane of triangle slot: the barycentric
// weights u, v of vertices 1 and 2, t, and det (0: the ray is parallel to the plane).
vec4 triangle_plane_hit(int slot, vec3 o, vec3 d) {
    vec3 v0 = triangle(3 * slot).xyz;
    vec3 e1 = triangle(3 * slot + 1).xyz;
    vec3 e2 = triangle(3 * slot + 2).xyz;
    vec3 pv = cross(d, e2);
    float det = dot(e1, pv);
    float inv_det = 1.0 / det;
    vec3 tv = o - v0;
    vec3 qv = cross(tv, e1);
    return vec4(dot(tv, pv) * inv_det, dot(d, qv) * inv_det, dot(e2, qv) * inv_det, det);
}

// Both sides; the barycentric bounds get a relative slack so that rays through a shared
// edge cannot fall between its two triangles.
void hit_triangle(int slot, vec3 o, vec3 d, bool mirrored, int group, inout Hit hit) {
    vec4 p = triangle_plane_hit(slot, o, d);
    float u = p.x, v = p.y, t = p.z, det = p.w;
    if (det != 0.0 && u >= -BARY_SLACK && v >= -BARY_SLACK && u + v <= 1.0 + BARY_SLACK
            && t >= near_plane && t < hit.t) {
        hit.t = t;
        hit.tri = slot;
        hit.group = group;
        hit.uv = vec2(u, v);
        // det = -dot(d, e1 x e2): positive when the ray meets the counter-clockwise side
        // (model matrices already applied), which a mirroring group transform turns round
        hit.front = (det > 0.0) != mirrored;
    }
}

void trace_group(int group, vec3 o_world, vec3 d_world, inout Hit hit) {
    mat4 m = groups[group].to_group;
    vec3 o = (m * vec4(o_world, 1.0)).xyz;
    vec3 d = mat3(m) * d_world;
    bool mirrored = groups[group].info.y != 0;
    vec3 dd = mix(d, vec3(1e-20), lessThan(abs(d), vec3(1e-20)));   // no 0 * inf in the slab test
    vec3 inv = 1.0 / dd;
    int node = groups[group].info.x;
    if (box_entry(node_lo(node).xyz, node_hi(node).xyz, o, inv, near_plane, hit.t) == MISS) return;
    // The stack holds the (first, count) words of the nodes still to visit, so that a pop
    // loads nothing: every step of the descent loads exactly the two children's records.
    ivec2 stack[STACK_DEPTH];
    int sp = 0;
    ivec2 cur = ivec2(floatBitsToInt(node_lo(node).w), floatBitsToInt(node_hi(node).w));
    // while-while: descend inner nodes until a leaf (lanes of one SIMD group do this together),
    // then test that leaf's triangles, so the leaf code is not in every step of the descent
    while (true) {
        while (cur.y == 0) {
            int first = cur.x;
            vec4 a_lo = node_lo(first), a_hi = node_hi(first);
            vec4 b_lo = node_lo(first + 1), b_hi = node_hi(first + 1);
            float ta = box_entry(a_lo.xyz, a_hi.xyz, o, inv, near_plane, hit.t);
            float tb = box_entry(b_lo.xyz, b_hi.xyz, o, inv, near_plane, hit.t);
            ivec2 a = ivec2(floatBitsToInt(a_lo.w), floatBitsToInt(a_hi.w));
            ivec2 b = ivec2(floatBitsToInt(b_lo.w), floatBitsToInt(b_hi.w));
            if (ta == MISS && tb == MISS) {
                if (sp == 0) break;
                cur = stack[--sp];
            } else if (tb == MISS) {
                cur = a;
            } else if (ta == MISS) {
                cur = b;
            } else {
                bool a_first = ta <= tb;
                stack[sp++] = a_first ? b : a;
                cur = a_first ? a : b;
            }
        }
        if (cur.y == 0) break;      // the descent ran out of nodes
        for (int i = 0; i < BVH_MAX_LEAF; ++i) {
            if (i < cur.y) hit_triangle(cur.x + i, o, d, mirrored, group, hit);
        }
        if (sp == 0) break;
        cur = stack[--sp];
    }
}

Hit trace(vec3 o, vec3 d) {
    Hit hit;
    hit.t = far_plane;
    hit.tri = -1;
    hit.group = -1;
    hit.uv = vec2(0.0);
    hit.front = true;
    for (int i = 0; i < GROUP_COUNT; ++i) trace_group(i, o, d, hit);
    return hit;
}

// The world normal a rasterizer would interpolate at a hit (forward.frag's
// normal_matrix * normal, the model part already applied), facing the ray.
vec3 hit_normal(Hit hit) {
    float w0 = 1.0 - hit.uv.x - hit.uv.y;
    vec3 n_group = w0 * normal_at(3 * hit.tri).xyz + hit.uv.x * normal_at(3 * hit.tri + 1).xyz
                 + hit.uv.y * normal_at(3 * hit.tri + 2).xyz;
    vec3 normal = safe_normalize(mat3(groups[hit.group].normal_matrix) * n_group, vec3(0.0, 1.0, 0.0));
    return hit.front ? normal : -normal;
}
