#version 430
#extension GL_ARB_shader_viewport_layer_array : require
// Layered geometry pass shared by stage 1 (G-buffers of the M references) and by
// ECVIR (all N views): one instanced draw per object, instance i -> layer i.
#include "common_views.glsl"

in vec3 in_position;
in vec3 in_normal;

uniform mat4 model;
uniform mat3 normal_matrix;
uniform int layer_base;   // first view of this draw in the bound view buffer

out vec3 v_world;
out vec3 v_normal;
flat out int v_view;
#ifdef HAS_DIFFUSE_TEXTURE
in vec2 in_uv;             // texture coordinates of a mesh file's textured parts
out vec2 v_uv;
#endif

void main() {
    int view = layer_base + gl_InstanceID;
    vec4 world = model * vec4(in_position, 1.0);
    v_world = world.xyz;
    v_normal = normal_matrix * in_normal;
    v_view = view;
#ifdef HAS_DIFFUSE_TEXTURE
    v_uv = in_uv;
#endif
    gl_Layer = gl_InstanceID;
    gl_Position = views[view].view_proj * world;
}
