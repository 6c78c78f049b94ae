#version 430
// Stage 2b, first: per reference row, the nearest view depth of a surface it sees, the
// first and the last column where it sees one (the last at BOUNDS_MAX_BASE on), and the
// minimum of every BOUNDS_BLOCK columns, then of every BOUNDS_SUPER_COLS (from
// BOUNDS_SUPER_BASE in the row: the walk's second level of skips; deep at the seed rig
// walks 8.5 steps a ray, half of them block skips), for the free-space test of background
// samples (common_freespace.glsl); and the maximum of every BOUNDS_BLOCK columns (from
// BOUNDS_MAX_BASE on, the same layout) for farwarp.comp. Nothing drawn counts as FREE_INF.
// One invocation per (row, reference).
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;

#include "common_gbuffer.glsl"
#include "common_camera.glsl"

uniform sampler2DArray ref_depth;
layout(std430, binding = BOUNDS_BUFFER) writeonly buffer Bounds { float bounds[]; };

void main() {
    int row = int(gl_GlobalInvocationID.x);
    if (row >= VIEW_H * N_REFS) return;
    int y = row % VIEW_H;
    int r = row / VIEW_H;
    int base = (r * VIEW_H + y) * BOUNDS_STRIDE;
    float row_min = FREE_INF;
    int first = ref_size.x, last = -1;   // the first and last column drawn
    float block_min = FREE_INF;
    float block_max = 0.0;
    float super_min = FREE_INF;
    for (int c = 0; c < ref_size.x; ++c) {
        float d = texelFetch(ref_depth, ivec3(c, y, r), 0).r;
        float z = d <= 0.0 ? FREE_INF : linear_depth(d, near_plane, far_plane);
        block_min = min(block_min, z);
        block_max = max(block_max, z);
        if (z < FREE_INF) {
            first = min(first, c);
            last = c;
        }
        if (c % BOUNDS_BLOCK == BOUNDS_BLOCK - 1 || c == ref_size.x - 1) {
            bounds[base + 2 + c / BOUNDS_BLOCK] = block_min;
            bounds[BOUNDS_MAX_BASE + base + 2 + c / BOUNDS_BLOCK] = block_max;
            row_min = min(row_min, block_min);
            super_min = min(super_min, block_min);
            block_min = FREE_INF;
            block_max = 0.0;
        }
        if (c % BOUNDS_SUPER_COLS == BOUNDS_SUPER_COLS - 1 || c == ref_size.x - 1) {
            bounds[base + BOUNDS_SUPER_BASE + c / BOUNDS_SUPER_COLS] = super_min;
            super_min = FREE_INF;
        }
    }
    bounds[base] = row_min;
    bounds[base + 1] = float(first);
    bounds[BOUNDS_MAX_BASE + base + 1] = float(last);
}
