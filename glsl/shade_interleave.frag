#version 430
// Stages 3+4 fused: for each panel subpixel, find its view (Eq. 11) and position,
// read that view's dense G-buffer sample and shade it with the view's own eye.
// Only displayed subpixels are shaded.
#include "common_deferred.glsl"
#include "common_interleave.glsl"

out vec4 frag_color;

void main() {
    ivec2 panel_px = ivec2(gl_FragCoord.xy);
    int l = panel_size.y - 1 - panel_px.y;
    vec3 rgb;
    ivec3 views = subpixel_views(panel_px.x, l);
    for (int i = 0; i < 3; ++i) {
        int view = views[i];
        rgb[i] = shade_dense(view, subpixel_source(panel_px, i, view_size))[i];
    }
    frag_color = vec4(rgb, 1.0);
}
