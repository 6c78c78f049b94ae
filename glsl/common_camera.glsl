// The camera array seen from a shader (hrtgl/cameras.py is the reference):
// view n sits at offset x_n = (n - (N-1)/2) * spacing along the centre camera's
// right axis, and every view shares the zero-parallax window (half extents
// zpp_half at distance zero_parallax).

uniform int n_views;
uniform float spacing;
uniform float zero_parallax;
uniform vec2 zpp_half;          // ZPP window half width, half height (scene units)
uniform vec3 cam_position;      // the centre camera
uniform vec3 cam_right;
uniform vec3 cam_up;
uniform vec3 cam_forward;
uniform float near_plane;
uniform float far_plane;
uniform ivec2 ref_size;         // reference views: the target size plus the guard band
uniform int ref_guard;          // guard band, pixels on each side of a reference view

float view_offset(int n) {
    return (float(n) - 0.5 * float(n_views - 1)) * spacing;
}

// The disparity term (hrtgl/cameras.py disparity_px): between cameras dx apart a point at view
// depth z shifts by dx * parallax(z) in ZPP units (times W / w_zpp for pixels); 0 on the ZPP,
// 1 at infinity. Callers multiply in the order (dx * parallax(z)) * px_per_unit, as written before.
float parallax(float z) {
    return 1.0 - zero_parallax / z;
}

vec3 view_eye(int n) {
    return cam_position + cam_right * view_offset(n);
}

// World position of the surface seen at pixel centre px of view n, at view depth z.
vec3 view_point(vec3 eye, int n, vec2 px_center, vec2 size, float z) {
    vec2 zpp = -zpp_half + px_center / size * 2.0 * zpp_half;
    zpp.x -= view_offset(n);
    vec2 xy = zpp * (z / zero_parallax);
    return eye + cam_right * xy.x + cam_up * xy.y + cam_forward * z;
}

// The inverse: window coordinates in view n (size: its pixels) of world point p, and
// whether p lies in front of the view (past half the near plane; nearer, the projection
// is not the rasterizer's, which clips there).
vec2 view_window(int n, vec3 p, vec2 size, out bool in_front) {
    vec3 rel = p - view_eye(n);
    float z = dot(rel, cam_forward);
    in_front = z > 0.5 * near_plane;
    vec2 zpp = vec2(dot(rel, cam_right), dot(rel, cam_up)) * (zero_parallax / z);
    zpp.x += view_offset(n);
    return (zpp + zpp_half) / (2.0 * zpp_half) * size;
}
