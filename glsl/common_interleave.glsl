// Stage 4's subpixel -> view map (paper Eq. 11; hrtgl/display.py explains the tables).
// Subpixel column k counts 0 .. 3 * panel width - 1, row l counts from the top.
// The two phase tables are one RGB32F texture (stages/interleave.py PanelMap): row 0, at
// panel column x, the column terms of its three subpixels k = 3 x + i; row 1, at l, the
// row term (r). On llvmpipe a storage-buffer load whose index differs across lanes is a
// loop over the lanes: the tables as storage buffers (a load per subpixel) and an integer %
// had ECVIR's interleave of 24 views of 320x240 onto the 8K panel at 445-506 ms, this at
// 267-314 (alternating runs; the same pass writing a constant: 51 ms).
uniform sampler2D panel_phases;
uniform ivec2 panel_size;
uniform int panel_views;
uniform bool invert_views;

// The views of the three subpixels of panel column x in row l.
ivec3 subpixel_views(int x, int l) {
    vec3 phase = fract(texelFetch(panel_phases, ivec2(x, 0), 0).rgb + texelFetch(panel_phases, ivec2(l, 1), 0).r);
    if (invert_views) phase = 1.0 - phase;
    // floor(phase * N + PHASE_EPS) lies in [0, N], N standing for view 0: a compare, where
    // an integer % (per lane on llvmpipe, which has no vector division) cost 60 ms
    ivec3 v = ivec3(floor(phase * float(panel_views) + PHASE_EPS));
    return v - panel_views * ivec3(greaterThanEqual(v, ivec3(panel_views)));
}

// The view pixel a subpixel shows: nearest sample at the subpixel's centre.
ivec2 subpixel_source(ivec2 panel_px, int i, ivec2 view_size) {
    vec2 at = vec2((float(panel_px.x) + (float(i) + 0.5) / 3.0), float(panel_px.y) + 0.5);
    ivec2 px = ivec2(floor(at * vec2(view_size) / vec2(panel_size)));
    return clamp(px, ivec2(0), view_size - 1);
}
