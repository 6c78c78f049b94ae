// The scene's material table (hrtgl/stages/geometry.py: SceneGeometry.material_records):
// one record per distinct Blinn-Phong material, indexed by the G-buffer's material index.
struct MaterialRecord {
    vec4 diffuse;     // rgb
    vec4 specular;    // rgb, a: shininess
};
layout(std430, binding = MATERIAL_BUFFER) readonly buffer Materials { MaterialRecord materials[]; };
