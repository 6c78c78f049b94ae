// Blinn-Phong shading (paper Eqs. 6-10, as fixed by the method notes).
// The one copy: the forward ECVIR pass and the HRT deferred pass both include it,
// so the ground truth and HRT cannot drift apart.
//
// l points from the surface to the light; shininess 0 means no specular term
// (never pow(0, 0)); ambient = M_diff * factor_amb * light colour; the result is
// clamped to [0, 1].
#include "common_math.glsl"

// LIGHT_COUNT is a define (the scene's light count): a loop whose trip count is known
// at compile time is unrolled, where a uniform-bounded loop runs ~9x slower on llvmpipe.
uniform vec4 light_position[LIGHT_COUNT];   // xyz: world position
uniform vec4 light_color[LIGHT_COUNT];      // rgb: colour, a: ambient factor


vec3 blinn_phong(vec3 p, vec3 n, vec3 eye, vec3 kd, vec3 ks, float shininess) {
    vec3 v = safe_normalize(eye - p, n);
    vec3 color = vec3(0.0);
    for (int i = 0; i < LIGHT_COUNT; ++i) {
        vec3 s = light_color[i].rgb;
        vec3 l = safe_normalize(light_position[i].xyz - p, n);
        float ndl = max(dot(n, l), 0.0);
        color += kd * s * light_color[i].a;        // ambient (Eq. 10)
        color += ndl * kd * s;                     // diffuse (Eq. 7)
        if (shininess > 0.0 && ndl > 0.0) {        // specular (Eqs. 8-9)
            vec3 h = safe_normalize(l + v, n);
            float ndh = max(dot(n, h), 0.0);
            color += pow(ndh, shininess) * ks * s;
        }
    }
    return clamp(color, 0.0, 1.0);
}
