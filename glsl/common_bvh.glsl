// The scene's BVHs (hrtgl/bvh.py, uploaded by hrtgl/stages/trace.py: SceneBVH) and the
// nearest-hit traversal, shared by BRT (brt.comp) and HRT's traced pixels (resolve.comp).
//
// One BVH per motion group (the objects the turntable turns, and the others), over the
// triangles with their model matrices applied: the world ray is carried into a group's
// space by the inverse group transform, without normalizing, so the ray parameter t is
// the same in every group and, for camera rays whose direction has a forward component
// of 1, it is the view depth: hits are kept in [near, far] like the rasterizer's clipping.
// Needs common_camera.glsl (near_plane, far_plane, view_window).

struct Group {             // objects that move together (hrtgl/stages/trace.py: motion_groups)
    mat4 to_group;        // world -> the group's space (its triangles' model matrices applied)
    mat4 normal_matrix;   // group normal -> world normal (upper 3x3)
    mat4 from_group;      // group -> world
    ivec4 info;           // x: root node, y: 1 if the transform mirrors (det < 0)
};
// A node is two RGBA32UI texels of a buffer texture over the node buffer:
//   lo: xyz the box's low corner (float bits), w the first child (inner) or first triangle (leaf)
//   hi: xyz its high corner (float bits), w the triangle count (0 = inner node)
// Texels, not a storage buffer: on llvmpipe a storage-buffer load whose index differs from
// lane to lane is a loop over the lanes, where a texel fetch is one gather (the descent
// loads two nodes a step in every lane; the city's trace at 24 views of 512x384, processes
// alternating: 883 / 954 -> 718 / 668 ms; the knot's at the seed rig, where a ray meets
// fewer nodes: 678 / 919 -> 673 / 637 ms, within the noise). Integer texels return the
// bits exactly (a float texel might flush the small integers' denormal bit patterns).
// The triangles stay a storage buffer: their loads sit in the leaf loop, where the lanes
// not at a leaf are masked off, and as texels they cost more than they saved.
layout(binding = UNIT_BVH_NODES) uniform usamplerBuffer bvh_nodes;   // (moderngl sets no samplerBuffer uniform)
layout(std430, binding = BVH_TRIANGLE_BUFFER) readonly buffer Triangles { vec4 triangles[]; };  // v0, e1, e2
layout(std430, binding = BVH_NORMAL_BUFFER) readonly buffer Normals { vec4 normals[]; };        // n0 (w: object), n1, n2
uvec4 node_lo(int i) { return texelFetch(bvh_nodes, 2 * i); }
uvec4 node_hi(int i) { return texelFetch(bvh_nodes, 2 * i + 1); }
#if BVH_SPLIT_SLOT
// Past what one storage block holds (BVH_SPLIT_SLOT triangles: stages/trace.py), the rest
// lie in a second block: both are read (clamped) and one kept, as a branch would run both
// in every lane on llvmpipe anyway (only such scenes pay for it).
layout(std430, binding = BVH_TRIANGLE_HI_BUFFER) readonly buffer TrianglesHi { vec4 triangles_hi[]; };
layout(std430, binding = BVH_NORMAL_HI_BUFFER) readonly buffer NormalsHi { vec4 normals_hi[]; };
const int SPLIT_VEC4 = 3 * BVH_SPLIT_SLOT;
vec4 triangle(int i) { return i < SPLIT_VEC4 ? triangles[min(i, SPLIT_VEC4 - 1)] : triangles_hi[max(i - SPLIT_VEC4, 0)]; }
vec4 normal_at(int i) { return i < SPLIT_VEC4 ? normals[min(i, SPLIT_VEC4 - 1)] : normals_hi[max(i - SPLIT_VEC4, 0)]; }
#else
vec4 triangle(int i) { return triangles[i]; }
vec4 normal_at(int i) { return normals[i]; }
#endif
layout(std430, binding = BRT_GROUP_BUFFER) readonly buffer Groups { Group groups[]; };

#include "common_ray_box.glsl"


struct Hit {
    float t;
    int tri;      // leaf slot in the triangle buffers, -1: nothing hit
    int group;
    vec2 uv;      // barycentric weights of vertices 1 and 2
    bool front;   // the ray sees the side a rasterizer calls front-facing
};

// Entry distance of the ray into the box of a node (its two texels, node_lo and node_hi): box_entry.
float node_entry(uvec4 lo, uvec4 hi, vec3 o, vec3 inv, float t_near, float t_far) {
    return box_entry(uintBitsToFloat(lo.xyz), uintBitsToFloat(hi.xyz), o, inv, t_near, t_far);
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

// A view's pixel-centre ray (trace_pixel) covers what the rasterizer would: every triangle
// the ray meets within TIE_NEAR (barycentric) of an edge is projected into the view and
// tested there, near an edge with its corners snapped to the rasterizer's 1/SUBPIXEL-pixel
// grid, edge functions at the pixel centre in double precision (exact for those integers), and a
// centre on an edge covered only by a left edge (the triangle lies to its right) or a
// horizontal edge with the triangle above it (FLAT_EDGE_COVERS_ABOVE, window y up; measured
// on llvmpipe, tests/test_raster_rule.py). Without this a ray through a centre on an edge
// meets both triangles or neither, and near an edge (a sliver seen edge-on, a wall's edge
// in a symmetric rig) the ray and the snapped edge disagree: one column of wall where the
// rasterizer shows what lies behind. A hit farther inside every edge is the ray's own
// (hit_triangle); on a triangle under about a tenth of a pixel that can differ from the
// snapped test (bumpy, seed rig: 58 of 99.5 M subpixels), which the city's slivers prefer.
bool tie_rule = false;
int tie_view;
vec2 tie_centre;      // window coordinates of the pixel centre
vec2 tie_size;        // the view's size in pixels

// Barycentric weights u, v (of vertices 1 and 2) inside the triangle, up to slack.
bool inside_by(float u, float v, float slack) {
    return u >= -slack && v >= -slack && u + v <= 1.0 + slack;
}

bool top_left(dvec2 e) {   // edge direction of a counter-clockwise triangle (interior on its left)
#if FLAT_EDGE_COVERS_ABOVE
    return e.y < 0.0lf || (e.y == 0.0lf && e.x > 0.0lf);
#else
    return e.y < 0.0lf || (e.y == 0.0lf && e.x < 0.0lf);
#endif
}

// The rasterizer's test on the corners snapped to its grid (exact in double precision).
bool snapped_covers(vec2 w0, vec2 w1, vec2 w2) {
    dvec2 p0 = round(dvec2(w0) * double(SUBPIXEL));
    dvec2 p1 = round(dvec2(w1) * double(SUBPIXEL));
    dvec2 p2 = round(dvec2(w2) * double(SUBPIXEL));
    double area = (p1.x - p0.x) * (p2.y - p0.y) - (p1.y - p0.y) * (p2.x - p0.x);
    if (area == 0.0lf) return false;                  // no area once snapped: not drawn
    if (area < 0.0lf) {
        dvec2 t = p1;
        p1 = p2;
        p2 = t;
    }
    dvec2 c = dvec2(tie_centre) * double(SUBPIXEL);
    dvec2 a[3] = dvec2[3](p0, p1, p2);
    for (int i = 0; i < 3; ++i) {
        dvec2 pa = a[i], e = a[(i + 1) % 3] - pa;
        double f = e.x * (c.y - pa.y) - e.y * (c.x - pa.x);
        if (f < 0.0lf || (f == 0.0lf && !top_left(e))) return false;
    }
    return true;
}

// Does the rasterizer cover the pixel centre with triangle slot? Where an edge passes within
// TIE_MARGIN pixels of the centre in window coordinates (snapping may move it across), the
// snapped test decides; elsewhere the ray's own barycentric test (which agrees with the
// rasterizer better than the window coordinates do on slivers seen edge-on, measured on the city).
bool raster_covers(int slot, int group, float u, float v) {
    mat4 to_world = groups[group].from_group;
    vec3 v0 = triangle(3 * slot).xyz;
    bool f0, f1, f2;
    vec2 w0 = view_window(tie_view, (to_world * vec4(v0, 1.0)).xyz, tie_size, f0);
    vec2 w1 = view_window(tie_view, (to_world * vec4(v0 + triangle(3 * slot + 1).xyz, 1.0)).xyz, tie_size, f1);
    vec2 w2 = view_window(tie_view, (to_world * vec4(v0 + triangle(3 * slot + 2).xyz, 1.0)).xyz, tie_size, f2);
    if (!(f0 && f1 && f2)) return inside_by(u, v, BARY_SLACK);   // clipped: the ray's test
    float area = (w1.x - w0.x) * (w2.y - w0.y) - (w1.y - w0.y) * (w2.x - w0.x);
    float orient = area < 0.0 ? -1.0 : 1.0;
    vec2 a[3] = vec2[3](w0, w1, w2);
    float nearest = 3.0e38;   // signed distance (pixels) to the nearest edge, > 0 inside
    for (int i = 0; i < 3; ++i) {
        vec2 e = a[(i + 1) % 3] - a[i];
        float len = length(e);
        float f = orient * (e.x * (tie_centre.y - a[i].y) - e.y * (tie_centre.x - a[i].x));
        nearest = min(nearest, len > 0.0 ? f / len : 0.0);
    }
    if (abs(nearest) > TIE_MARGIN) return inside_by(u, v, BARY_SLACK);
    return snapped_covers(w0, w1, w2);
}

// Both sides; the barycentric bounds get a relative slack so that rays through a shared
// edge cannot fall between its two triangles.
//
// With the tie rule (trace_pixel) a hit within TIE_NEAR of an edge is not decided here:
// llvmpipe runs the code of every branch in every lane, so raster_covers in the leaf loop
// would cost every triangle tested its projection. Such a hit is kept pending instead, the
// TIE_PENDING nearest of them in front of the nearest decided hit (only decided hits shorten
// the ray, so no node that holds a rival of a pending hit is passed over), and decided once
// the traversal is done (trace_pixel). Where more were met than kept and the rasterizer
// covers none of those kept, the ray is traced again for the next ones behind them.
struct Pending {
    float t;
    int slot;
    int group;
    vec2 uv;
    bool front;
};
int tie_pending;                // pending hits kept: pend0, then pend1
bool tie_overflow;              // more were met than kept (the farther ones were dropped)
float tie_after_t;              // only hits behind (tie_after_t, tie_after_slot) are kept
int tie_after_slot;
Pending pend0, pend1;
#if TIE_PENDING != 2
#error "keep_pending keeps two: pend0 and pend1 (hrtgl/stages/trace.py TIE_PENDING)"
#endif

bool later(float t, int slot, float than_t, int than_slot) {   // (t, slot) ordered after
    return t > than_t || (t == than_t && slot > than_slot);
}

void keep_pending(Pending c) {
    if (!later(c.t, c.slot, tie_after_t, tie_after_slot)) return;   // decided in an earlier traversal
    if (tie_pending == 0) {
        pend0 = c;
        tie_pending = 1;
    } else if (tie_pending == 1) {
        pend1 = c;
        tie_pending = 2;
    } else {
        tie_overflow = true;
        // keep the two nearest: c replaces the farther of the two kept if it lies in front
        bool far0 = later(pend0.t, pend0.slot, pend1.t, pend1.slot);
        Pending farther = far0 ? pend0 : pend1;
        if (later(farther.t, farther.slot, c.t, c.slot)) {
            if (far0) pend0 = c;
            else pend1 = c;
        }
    }
}

void hit_triangle(int slot, vec3 o, vec3 d, bool mirrored, int group, inout Hit hit) {
    vec4 p = triangle_plane_hit(slot, o, d);
    float u = p.x, v = p.y, t = p.z, det = p.w;
    // det = -dot(d, e1 x e2): positive when the ray meets the counter-clockwise side
    // (model matrices already applied), which a mirroring group transform turns round
    bool front = (det > 0.0) != mirrored;
    if (det != 0.0 && inside_by(u, v, tie_rule ? TIE_NEAR : BARY_SLACK) && t >= near_plane && t < hit.t) {
        if (!tie_rule || min(min(1.0 - u - v, u), v) > TIE_NEAR) {   // decided: well inside every edge
            hit.t = t;
            hit.tri = slot;
            hit.group = group;
            hit.uv = vec2(u, v);
            hit.front = front;
        } else {
            keep_pending(Pending(t, slot, group, vec2(u, v), front));
        }
    }
}

// Pending hit c where the rasterizer covers it and it lies in front of hit.
bool take_if_covered(Pending c, inout Hit hit) {
    if (!(c.t < hit.t && raster_covers(c.slot, c.group, c.uv.x, c.uv.y))) return false;
    hit.t = c.t;
    hit.tri = c.slot;
    hit.group = c.group;
    hit.uv = c.uv;
    hit.front = c.front;
    return true;
}

void trace_group(int group, vec3 o_world, vec3 d_world, inout Hit hit) {
    mat4 m = groups[group].to_group;
    vec3 o = (m * vec4(o_world, 1.0)).xyz;
    vec3 d = mat3(m) * d_world;
    bool mirrored = groups[group].info.y != 0;
    vec3 inv = ray_inverse(d);
    int node = groups[group].info.x;
    uvec4 root_lo = node_lo(node), root_hi = node_hi(node);
    if (node_entry(root_lo, root_hi, o, inv, near_plane, hit.t) == MISS) return;
    // The stack holds the (first, count) words of the nodes still to visit, so that a pop
    // loads nothing: every step of the descent loads exactly the two children's records.
    ivec2 stack[STACK_DEPTH];
    int sp = 0;
    ivec2 cur = ivec2(root_lo.w, root_hi.w);
    // while-while: descend inner nodes until a leaf (lanes of one SIMD group do this together),
    // then test that leaf's triangles, so the leaf code is not in every step of the descent
    while (true) {
        while (cur.y == 0) {
            int first = cur.x;
            uvec4 a_lo = node_lo(first), a_hi = node_hi(first);
            uvec4 b_lo = node_lo(first + 1), b_hi = node_hi(first + 1);
            float ta = node_entry(a_lo, a_hi, o, inv, near_plane, hit.t);
            float tb = node_entry(b_lo, b_hi, o, inv, near_plane, hit.t);
            ivec2 a = ivec2(a_lo.w, a_hi.w);
            ivec2 b = ivec2(b_lo.w, b_hi.w);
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

Hit no_hit() {
    Hit hit;
    hit.t = far_plane;
    hit.tri = -1;
    hit.group = -1;
    hit.uv = vec2(0.0);
    hit.front = true;
    return hit;
}

Hit trace(vec3 o, vec3 d) {
    Hit hit = no_hit();
    for (int i = 0; i < GROUP_COUNT; ++i) trace_group(i, o, d, hit);
    return hit;
}

// The ray of view n's pixel centre (window coordinates; size: the view's), d (view depth 1
// at t = 1): covering what the rasterizer would (raster_covers). One traversal a pass of
// the loop: the first, and one more wherever more pending hits were met than kept and
// the rasterizer covers neither of those kept (one copy of the traversal in the shader,
// where the retrace had a second; the same hits, and the same speed within the noise).
Hit trace_pixel(vec3 o, vec3 d, int n, vec2 centre, vec2 size) {
    tie_rule = true;
    tie_view = n;
    tie_centre = centre;
    tie_size = size;
    tie_after_t = -1.0;   // before any hit (t >= near_plane > 0)
    tie_after_slot = -1;
    Hit hit = no_hit();
    bool again = true;
    while (again) {
        tie_pending = 0;
        tie_overflow = false;
        for (int i = 0; i < GROUP_COUNT; ++i) trace_group(i, o, d, hit);   // hit: the decided one so far
        // the nearer first: pend0 and pend1 are not in order
        bool first0 = !later(pend0.t, pend0.slot, pend1.t, pend1.slot);
        Pending near = first0 || tie_pending < 2 ? pend0 : pend1;
        Pending far = first0 || tie_pending < 2 ? pend1 : pend0;
        bool taken = tie_pending > 0 && take_if_covered(near, hit);
        taken = taken || (tie_pending > 1 && take_if_covered(far, hit));
        // the dropped ones lie behind both kept: only where neither is covered do they count
        again = !taken && tie_overflow;
        tie_after_t = far.t;
        tie_after_slot = far.slot;
    }
    tie_rule = false;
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
