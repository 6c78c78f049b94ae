#version 430
#extension GL_ARB_shader_viewport_layer_array : require
// One triangle covering the target; instance i draws into layer i (evaluation passes).
flat out int v_layer;

void main() {
    vec2 pos = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(pos * 2.0 - 1.0, 0.0, 1.0);
    v_layer = gl_InstanceID;
    gl_Layer = gl_InstanceID;
}
