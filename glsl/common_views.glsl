// Per-view camera records, uploaded once per rig change (hrtgl/cameras.py: view_records).
// view_proj: world -> clip (reversed-Z), eye: world-space camera position (w unused).
struct View {
    mat4 view_proj;
    vec4 eye;
};
layout(std430, binding = VIEW_BUFFER) readonly buffer Views {
    View views[];
};
