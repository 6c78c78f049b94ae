#version 430
// The player's overlay: one textured rectangle covering the viewport (a 4-vertex strip).
out vec2 v_uv;

void main() {
    vec2 pos = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
    v_uv = vec2(pos.x, 1.0 - pos.y);   // the texture's rows are top-down (Pillow's order)
    gl_Position = vec4(pos * 2.0 - 1.0, 0.0, 1.0);
}
