#version 430
// Stage 4 for methods that produce colour views (ECVIR): each panel subpixel takes
// its channel from its view (Eq. 11).
#include "common_interleave.glsl"

uniform sampler2DArray view_colors;
uniform ivec2 view_size;
out vec4 frag_color;

void main() {
    ivec2 panel_px = ivec2(gl_FragCoord.xy);
    int l = panel_size.y - 1 - panel_px.y;
    vec3 rgb;
    ivec3 views = subpixel_views(panel_px.x, l);
    for (int i = 0; i < 3; ++i) {
        int view = views[i];
        rgb[i] = texelFetch(view_colors, ivec3(subpixel_source(panel_px, i, view_size), view), 0)[i];
    }
    frag_color = vec4(rgb, 1.0);
}
