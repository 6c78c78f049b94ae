// Small guarded helpers (GLSL leaves normalize(vec3(0)) and pow(0, 0) undefined).

vec3 safe_normalize(vec3 v, vec3 fallback) {
    float len2 = dot(v, v);
    return len2 > 1e-30 ? v * inversesqrt(len2) : fallback;
}
