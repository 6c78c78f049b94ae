// Free-space test for background samples (stage 2b, freespace.comp), and for the other
// reference's fills of the nearer one's disocclusions over the stretch of the ray in front
// of them (VERIFY_FILLS: the same walk from that stretch's far end).
// A background sample ("nothing drawn", moved as if infinitely far) only says that its
// reference's ray met nothing. The target pixel's own ray may still meet a surface that
// no reference saw (a disocclusion): the floor seen through a ring, say. The background
// is accepted only where the two references that bracket the view (FREE_SPACE_RANKS)
// together see past every point of the target's ray: the nearer one walks the ray from
// its far end, and where it meets a stretch it cannot see, the other walks the rest (a ray
// that passes behind an object in the nearer reference's sight often passes in front of
// it in the other's, which looks from the other side). Elsewhere the pixel is traced
// (--resolve trace) or filled. Measured in one process at the seed rig (100 views of
// 1024x768, rotating order, 2 rounds), against the nearer reference alone: knot trace
// 1,307 -> 948 ms, free_space 1,444 -> 1,749 ms; deep trace 4,291 -> 3,125 ms, free_space
// 3,251 -> 4,167 ms: the frame the same within the noise, with fewer rays (deep at 50 views
// of 512x384: 2.13 M traced with the nearer one alone and no margin, 1.30 M). The other walking the hull of every stretch the first cannot see (which makes the
// first walk the whole ray) halved deep's rays again, but its walks cost more than that
// saved (knot +1.2 s). The farther references proved no more (knot, deep, 50 views of
// 512x384): their rays run longer across their rows.
//
// A point at view depth z on the ray of target pixel centre X projects into reference r
// at u(z) = X - D + D * d_h / z (target-pixel units, D = (x_target - x_ref) * W / w_zpp),
// so the ray is the row segment from u(far_depth) to u(z_lo), z_lo being the nearest
// depth reference r sees in that row (anything nearer is free) and far_depth a bound
// of the scene's depth (anything farther is empty). Column by column, the
// reference must see a surface FREE_MARGIN farther than the ray's farthest point in the
// column, or nothing (a surface just behind the ray may bulge in front of it between two
// samples: a ray grazing it; deep had three such pixels shown as background where the
// margin was 0 and only the nearest point counted).
// A per-row, per-block minimum of the references' depth (depthbounds.comp) skips the
// blocks that are all farther. A ray leaving the reference's frame is not proven.
// Needs: common_camera.glsl, common_gbuffer.glsl, ref_depth, ref_view, px_per_unit, far_depth and
// the bounds.

// The depth bounds (depthbounds.comp) at [(ref * VIEW_H + y) * BOUNDS_STRIDE]: row min, first
// drawn column, block mins, super-block mins from BOUNDS_SUPER_BASE; read as a buffer
// texture (stages/dense.py): the walk's loads differ across lanes, and on llvmpipe a
// storage-buffer load is then a loop over the lanes, a texel fetch one gather (seed rig,
// alternating processes: deep's free_space 3,588 / 3,785 -> 3,355 / 3,315 ms, the knot's
// the same, 1,080 ms).
layout(binding = UNIT_DEPTH_BOUNDS) uniform samplerBuffer depth_bounds;   // (moderngl sets no samplerBuffer uniform)
float bounds_at(int i) { return texelFetch(depth_bounds, i).r; }

float ref_z(int r, int col, int y) {
    float d = texelFetch(ref_depth, ivec3(col, y, r), 0).r;
    return d <= 0.0 ? FREE_INF : linear_depth(d, near_plane, far_plane);
}

// Parameter t = d_h / z along the target ray (0 at infinity): the ray's point at t lies
// at u = u_inf + D * t in a reference, so a reference column holds one interval of t.

float ray_d(int r, int v) { return (view_offset(v) - view_offset(ref_view[r])) * px_per_unit; }

// The reference column of the ray's point at t (u_inf: the ray's column at infinity, in
// target pixels). Nondecreasing in u_inf, so in the target pixel's x (free_row_spans).
int ray_column(float u_inf, float D, float t) { return int(floor(u_inf + D * t + float(ref_guard))); }

// Does reference r0 see the points of view v's pixel (x, y)'s ray with t in [t_from, t_to]
// free? It walks them column by column from the far end, skipping blocks that lie wholly
// behind the ray. At the first column it cannot see, [t_from, t_to] becomes what is left
// (from that column's far end on), for the next reference. (Letting another reference
// vouch for each hidden column on its own, column by column, cost more than tracing the
// pixel: deep, 512x384, 6.2 s against 1.2 s for the test and 1.1 s more tracing; the
// trace is exact.)
bool ray_free_in(int r0, int v, int x, int y, inout float t_from, inout float t_to) {
    float D = ray_d(r0, v);
    float g = float(ref_guard);
    float u_inf = float(x) + 0.5 - D;
    if (abs(D) < 1e-6) {
        int c = int(floor(u_inf + g));
        // (the stretch from t_from on: nothing nearer than its far end, as the walk's margin asks)
        if (c >= 0 && c < ref_size.x) return t_from <= 0.0 ? ref_z(r0, c, y) >= FREE_INF
                                                            : ref_z(r0, c, y) >= zero_parallax / t_from * (1.0 + FREE_MARGIN);
    }
    int base = (r0 * VIEW_H + y) * BOUNDS_STRIDE;
    float z_lo = bounds_at(base);                              // nearer than this: free in r0
    float t_hi = min(z_lo >= FREE_INF ? 0.0 : zero_parallax / z_lo, t_to);
    // farther than every surface of the scene: empty. (Not the farthest surface this
    // reference sees in the row: the far inside of a ring, seen through it by the target
    // alone, lies beyond that.)
    float t_lo = max(z_lo >= FREE_INF ? 0.0 : zero_parallax / far_depth, t_from);
    if (t_lo > t_hi) return true;                           // all of [t_from, t_to] is free there
    int c0 = ray_column(u_inf, D, t_lo);
    int c1 = ray_column(u_inf, D, t_hi);
    // no surface in that stretch of the row: all of it is free (the walk would say so, block by block)
    int lo_c = min(c0, c1), hi_c = max(c0, c1);
    if (lo_c >= 0 && hi_c < ref_size.x
            && (hi_c < int(bounds_at(base + 1)) || lo_c > int(bounds_at(BOUNDS_MAX_BASE + base + 1)))) return true;
    int step = c1 >= c0 ? 1 : -1;
    int c = c0;
    for (int n = 0; n <= 2 * ref_size.x; ++n) {
        float lo = (D > 0.0 ? float(c) : float(c + 1)) - g;   // column edge nearer u_inf
        float hi = (D > 0.0 ? float(c + 1) : float(c)) - g;
        float ta = max((lo - u_inf) / D, t_lo);               // the column's farthest point
        float tb = min((hi - u_inf) / D, t_hi);               // ... and nearest
        float z_far = ta <= 0.0 ? FREE_INF : zero_parallax / ta * (1.0 + FREE_MARGIN);
        bool inside = c >= 0 && c < ref_size.x;
        bool free_here = false;
        if (inside) {
            int s = c / BOUNDS_SUPER_COLS;
            float s_min = bounds_at(base + BOUNDS_SUPER_BASE + s);
            if (s_min >= FREE_INF || s_min > z_far) {      // the rest of this super-block is free
                int last = step > 0 ? s * BOUNDS_SUPER_COLS + BOUNDS_SUPER_COLS - 1 : s * BOUNDS_SUPER_COLS;
                if ((c1 - last) * step <= 0) return true;
                c = last + step;
                continue;
            }
            int b = c / BOUNDS_BLOCK;
            float b_min = bounds_at(base + 2 + b);
            if (b_min >= FREE_INF || b_min > z_far) {      // the rest of this block is free
                int last = step > 0 ? b * BOUNDS_BLOCK + BOUNDS_BLOCK - 1 : b * BOUNDS_BLOCK;
                if ((c1 - last) * step <= 0) return true;
                c = last + step;
                continue;
            }
            free_here = tb <= 0.0 || ref_z(r0, c, y) >= z_far;
        }
        if (!free_here) {
            // the walk runs from the far end: all before this column is free, the rest unknown
            t_from = ta;
            t_to = t_hi;
            return false;
        }
        if (c == c1) return true;
        c += step;
    }
    return false;                                           // (a ray longer than the loop allows)
}

// Do the references that bracket view v see every point of pixel (x, y)'s ray with t >=
// t_start free (0: the whole ray, for a background sample)? (One call site in a loop:
// llvmpipe runs every inlined copy in every lane.)
bool ray_seen_from(int v, int x, int y, float t_start) {
    float t_from = t_start, t_to = FREE_INF;
    for (int k = 0; k < FREE_SPACE_RANKS; ++k) {
        if (ray_free_in(int(ref_of_rank[v * N_REFS + k]), v, x, y, t_from, t_to)) return true;
    }
    return false;
}

// The pixels of view v's row y that the nearer bracketing reference proves free without a
// walk (ray_free_in's first tests, which read nothing of the pixel): those whose ray
// stays inside its frame, x in [s.x, s.y], and meets its row only where nothing is
// drawn, x <= s.z or x >= s.w. Both columns a ray's ends project to are nondecreasing
// in x, so each bound is found by bisection; each is then moved FREE_ROW_MARGIN pixels
// inwards, so that rounding (the same sums compiled twice) can never prove a pixel that
// ray_free_in would not: those pixels take the whole test. Measured (knot, seed rig):
// 27 M of the 32 M rays the test walked end at these tests, and the test over every
// pixel cost 1.2 s, of which the loads of its key and link 0.2 s (freespace.comp).
ivec4 free_row_spans(int v, int y) {
    const ivec4 NONE = ivec4(VIEW_W, -1, -1, VIEW_W);
    int r0 = int(ref_of_rank[v * N_REFS]);
    float D = ray_d(r0, v);
    if (abs(D) < 1e-6) return NONE;   // ray_free_in reads the pixel's own column
    int base = (r0 * VIEW_H + y) * BOUNDS_STRIDE;
    float z_lo = bounds_at(base);
    float t_hi = min(z_lo >= FREE_INF ? 0.0 : zero_parallax / z_lo, FREE_INF);
    float t_lo = max(z_lo >= FREE_INF ? 0.0 : zero_parallax / far_depth, 0.0);
    if (t_lo > t_hi) return ivec4(0, VIEW_W - 1, VIEW_W - 1, 0);   // every ray is free there
    int first = int(bounds_at(base + 1)), last = int(bounds_at(BOUNDS_MAX_BASE + base + 1));
    // first x (0 .. VIEW_W) where each nondecreasing condition holds
    int bound[4];
    for (int k = 0; k < 4; ++k) {
        int lo = 0, hi = VIEW_W;
        while (lo < hi) {
            int mid = (lo + hi) / 2;
            float u_inf = float(mid) + 0.5 - D;
            int c0 = ray_column(u_inf, D, t_lo), c1 = ray_column(u_inf, D, t_hi);
            int lo_c = min(c0, c1), hi_c = max(c0, c1);
            bool holds = k == 0 ? lo_c >= 0 : k == 1 ? hi_c >= ref_size.x : k == 2 ? hi_c >= first : lo_c > last;
            if (holds) hi = mid; else lo = mid + 1;
        }
        bound[k] = lo;
    }
    return ivec4(bound[0] + FREE_ROW_MARGIN, bound[1] - 1 - FREE_ROW_MARGIN,
                 bound[2] - 1 - FREE_ROW_MARGIN, bound[3] + FREE_ROW_MARGIN);
}

