// Stage 4's subpixel -> view map (paper Eq. 11; hrtgl/viewmap.py Display.phase_tables).
// Subpixel column k counts 0 .. 3 * panel width - 1, row l counts from the top. The column
// term frac(a k + c) and the row term frac(b l) are computed here in double precision, as
// phase_tables computes them in numpy (a product, then a sum: `precise` keeps the two
// roundings apart, where a fused multiply-add would round once), then rounded to float as
// that table is before the two are added: the same view for every subpixel (tested against
// Display.view_map on a Looking Glass calibration with an offset, reversed subpixels and
// inverted views). Read from a table texture instead (RGB32F: a column's three terms and
// a row's), the two fetches cost more than this arithmetic on llvmpipe: ECVIR's interleave
// of 24 views of 320x240 onto the 8K panel 199.8 -> 162.6 ms (tools/glsl_ab.py, 7 rounds,
// the panel identical; seed-8k's coefficients written in as constants: 145.9). (Storage-
// buffer tables and an integer % had cost 445-506 ms: on llvmpipe a storage-buffer load
// whose index differs across lanes is a loop over the lanes.)
uniform double phase_a;          // Display.phase_a, phase_b, phase_c
uniform double phase_b;
uniform double phase_c;
uniform ivec3 subpixel_order;    // Display.subpixel_order: k = 3 x + subpixel_order[i]
uniform ivec2 panel_size;
uniform int panel_views;
uniform bool invert_views;

// The views of the three subpixels of panel column x in row l.
ivec3 subpixel_views(int x, int l) {
    precise dvec3 k = dvec3(ivec3(3 * x) + subpixel_order) * phase_a + phase_c;
    precise double r = double(l) * phase_b;
    precise dvec3 col = k - floor(k);   // (numpy's mod by 1: the same value, rounded once)
    precise double row = r - floor(r);
    vec3 phase = fract(vec3(col) + float(row));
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
