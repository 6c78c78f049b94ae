// The scene's material table (hrtgl/stages/geometry.py: SceneGeometry.material_records):
// one record per distinct (Blinn-Phong material, texture), indexed by the G-buffer's
// material index.
struct MaterialRecord {
    vec4 diffuse;        // rgb
    vec4 specular;       // rgb, a: shininess
    vec4 texture_mean;   // rgb: the mean colour of its diffuse texture (1 where untextured)
};
layout(std430, binding = MATERIAL_BUFFER) readonly buffer Materials { MaterialRecord materials[]; };
