// The scene's material table (hrtgl/stages/geometry.py: SceneGeometry.material_records):
// one record per distinct (Blinn-Phong material, texture), indexed by the G-buffer's
// material index, three RGBA32F texels of a buffer texture each:
//   3m      diffuse rgb
//   3m + 1  specular rgb, a: shininess
//   3m + 2  rgb: the mean colour of its diffuse texture (1 where untextured),
//           w: its slot among the traced hits' textures (-1 where untextured)
// Texels, not a storage buffer: where the index differs from lane to lane, llvmpipe loads
// from a storage buffer one lane at a time and fetches texels in one gather (the knot's
// deferred shading in one process, tools/glsl_ab.py: 70.3 -> 63.8 ms at 24 views of
// 320x240; at the seed rig within the noise, 1,377 -> 1,016 and 914 -> 938 ms).
layout(binding = UNIT_MATERIALS) uniform samplerBuffer material_texels;

vec4 material_diffuse(int m) { return texelFetch(material_texels, 3 * m); }
vec4 material_specular(int m) { return texelFetch(material_texels, 3 * m + 1); }
vec4 material_texture_mean(int m) { return texelFetch(material_texels, 3 * m + 2); }
