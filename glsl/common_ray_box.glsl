// A ray against axis-aligned boxes (the slab test), shared by the BVH traversal
// (common_bvh.glsl) and edges.comp's boxes out of the references' frames.

const float MISS = 3.0e38;   // box_entry of a box the ray misses

// 1 / d per axis, an axis the ray runs (nearly) parallel to taken as 1e-20 (no 0 * inf in
// the slab test).
vec3 ray_inverse(vec3 d) {
    return 1.0 / mix(d, vec3(1e-20), lessThan(abs(d), vec3(1e-20)));
}

// Entry distance of the ray o + t d (inv = ray_inverse(d)) into a box, or a miss (> t_far).
float box_entry(vec3 lo, vec3 hi, vec3 o, vec3 inv, float t_near, float t_far) {
    vec3 t0 = (lo - o) * inv;
    vec3 t1 = (hi - o) * inv;
    vec3 tmin = min(t0, t1);
    vec3 tmax = max(t0, t1);
    float tn = max(max(tmin.x, tmin.y), max(tmin.z, t_near));
    float tf = min(min(tmax.x, tmax.y), min(tmax.z, t_far));
    return tn <= tf ? tn : MISS;
}
