// Stage 4's subpixel -> view map (paper Eq. 11; hrtgl/display.py explains the tables).
// Subpixel column k counts 0 .. 3 * panel width - 1, row l counts from the top.
layout(std430, binding = COL_PHASE_BUFFER) readonly buffer ColPhase { float col_phase[]; };
layout(std430, binding = ROW_PHASE_BUFFER) readonly buffer RowPhase { float row_phase[]; };
uniform ivec2 panel_size;
uniform int panel_views;
uniform bool invert_views;

int subpixel_view(int k, int l) {
    float phase = fract(col_phase[k] + row_phase[l]);
    if (invert_views) phase = 1.0 - phase;
    return int(floor(phase * float(panel_views) + PHASE_EPS)) % panel_views;
}

// The view pixel a subpixel shows: nearest sample at the subpixel's centre.
ivec2 subpixel_source(ivec2 panel_px, int i, ivec2 view_size) {
    vec2 at = vec2((float(panel_px.x) + (float(i) + 0.5) / 3.0), float(panel_px.y) + 0.5);
    ivec2 px = ivec2(floor(at * vec2(view_size) / vec2(panel_size)));
    return clamp(px, ivec2(0), view_size - 1);
}
