#version 430
// BRT, backward ray tracing (the seed's Table 3 baseline): one primary ray per sample,
// nearest hit through the scene's BVHs (hrtgl/bvh.py), shaded with the shared Blinn-Phong.
//
// BRT_MODE == BRT_PANEL: one invocation per panel pixel; each of its three subpixels finds
//   its view (Eq. 11, common_interleave.glsl) and the view pixel it samples, and traces
//   that view camera's ray through the pixel centre: the panel ECVIR's views would give.
// BRT_MODE == BRT_VIEWS: every pixel of every view (evaluation against ECVIR).
// BRT_MODE == BRT_RAYS: rays from a buffer, hits to a buffer (tests of the traversal).
// The BVHs and their traversal: common_bvh.glsl.
layout(local_size_x = WG_X, local_size_y = WG_Y, local_size_z = 1) in;

#include "common_camera.glsl"
#include "common_shading.glsl"
#if BRT_MODE == BRT_PANEL
#include "common_interleave.glsl"
#endif

#include "common_bvh.glsl"
#include "common_materials.glsl"
#include "common_hit_surface.glsl"

uniform vec3 background;
uniform ivec2 view_size;
uniform ivec3 origin;     // first invocation of this dispatch (work is split into chunks)

// The colour a rasterizer would give pixel px of view n (forward.frag's shading).
vec3 shade_pixel(int n, ivec2 px) {
    vec3 eye = view_eye(n);
    // direction to the pixel centre's point at view depth 1: t is the view depth
    vec2 centre = vec2(px) + 0.5;
    vec3 d = view_point(vec3(0.0), n, centre, vec2(view_size), 1.0);
    Hit hit = trace_pixel(eye, d, n, centre, vec2(view_size));
    if (hit.tri < 0) return background;
    int m = hit_material(hit);
    vec3 tex = hit_texture_color(hit, m, eye, d, view_point(vec3(0.0), n, centre + vec2(1.0, 0.0), vec2(view_size), 1.0),
                                 view_point(vec3(0.0), n, centre + vec2(0.0, 1.0), vec2(view_size), 1.0)).rgb;
    return blinn_phong(eye + d * hit.t, hit_normal(hit), eye, material_diffuse(m).rgb * tex,
                       material_specular(m).rgb, material_specular(m).a);
}

#if BRT_MODE == BRT_PANEL
layout(rgba8, binding = BRT_IMAGE) uniform writeonly image2D panel_image;

void main() {
    ivec2 panel_px = ivec2(gl_GlobalInvocationID.xy) + origin.xy;
    if (panel_px.x >= panel_size.x || panel_px.y >= panel_size.y) return;
    int l = panel_size.y - 1 - panel_px.y;   // Eq. 11 counts rows from the top
    vec3 rgb;
    ivec3 views = subpixel_views(panel_px.x, l);
    for (int i = 0; i < 3; ++i) {
        int view = views[i];
        rgb[i] = shade_pixel(view, subpixel_source(panel_px, i, view_size))[i];
    }
    imageStore(panel_image, panel_px, vec4(rgb, 1.0));
}

#elif BRT_MODE == BRT_VIEWS
layout(rgba8, binding = BRT_IMAGE) uniform writeonly image2DArray view_image;

void main() {
    ivec3 g = ivec3(gl_GlobalInvocationID) + origin;
    if (g.x >= view_size.x || g.y >= view_size.y) return;
    imageStore(view_image, g, vec4(shade_pixel(g.z, g.xy), 1.0));
}

#elif BRT_MODE == BRT_RAYS
struct Ray { vec4 o; vec4 d; };
struct RayHit { float t; int group; int tri; int front; };
layout(std430, binding = BRT_RAY_BUFFER) readonly buffer Rays { Ray rays[]; };
layout(std430, binding = BRT_HIT_BUFFER) writeonly buffer Hits { RayHit hits[]; };
uniform int ray_count;

void main() {
    int i = int(gl_GlobalInvocationID.x) + origin.x;
    if (i >= ray_count) return;
    Hit hit = trace(rays[i].o.xyz, rays[i].d.xyz);
    hits[i] = RayHit(hit.tri < 0 ? -1.0 : hit.t, hit.group, hit.tri, hit.front ? 1 : 0);
}
#endif
