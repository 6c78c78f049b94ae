#version 430
// DIBR's final pass: for each panel subpixel, find its view (Eq. 11) and position and
// take the warped reference colour there (the same dense lookup as HRT's
// shade_interleave.frag, without the shading).
#include "common_dibr.glsl"
#include "common_interleave.glsl"

out vec4 frag_color;

void main() {
    ivec2 panel_px = ivec2(gl_FragCoord.xy);
    int l = panel_size.y - 1 - panel_px.y;
    vec3 rgb;
    ivec3 views = subpixel_views(panel_px.x, l);
    for (int i = 0; i < 3; ++i) {
        int view = views[i];
        rgb[i] = dibr_color(view, subpixel_source(panel_px, i, view_size))[i];
    }
    frag_color = vec4(rgb, 1.0);
}
