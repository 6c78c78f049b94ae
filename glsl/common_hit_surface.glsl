// What a traced hit's surface is made of (resolve.comp: HRT's traced pixels; brt.comp):
// its record in the scene's material table (common_materials.glsl), the one the G-buffer
// pass would write for that triangle, and on a textured part its texture colour, sampled
// as the rasterizer samples it: the texture coordinates interpolated across the triangle
// like any vertex attribute, and the mip level from their derivatives across the pixel,
// taken from the rays of the neighbouring pixels where they meet the triangle's plane
// (ray differentials; the rasterizer differences its 2x2 pixel quads instead).
// Buffers and textures: hrtgl/stages/trace.py (SceneBVH). Needs common_bvh.glsl and
// common_materials.glsl.

layout(std430, binding = SLOT_MATERIAL_BUFFER) readonly buffer SlotMaterials { int slot_material[]; };
#if HIT_TEXTURES > 0
layout(std430, binding = SLOT_UV_BUFFER) readonly buffer SlotUVs { vec2 slot_uv[]; };   // 3 per slot
uniform sampler2D hit_textures[HIT_TEXTURES];
#endif

int hit_material(Hit hit) { return slot_material[hit.tri]; }

// The barycentric weights (of vertices 1 and 2) where the ray o + t d (group space) meets
// the plane of triangle slot (common_bvh.glsl); (0, 0) for a ray parallel to it.
vec2 plane_barycentrics(int slot, vec3 o, vec3 d) {
    vec4 p = triangle_plane_hit(slot, o, d);
    return p.w == 0.0 ? vec2(0.0) : p.xy;
}

// The diffuse texture colour of a hit of the ray o + t d (world space); d_dx, d_dy: the
// rays of the pixels one to the right and one up. a = 0 where the hit's material has no
// texture here (untextured, or past the HIT_TEXTURES the stage binds): rgb is then 1.
vec4 hit_texture_color(Hit hit, int material, vec3 o, vec3 d, vec3 d_dx, vec3 d_dy) {
#if HIT_TEXTURES > 0
    int k = int(material_texture_mean(material).w);
    if (k < 0 || k >= HIT_TEXTURES) return vec4(1.0, 1.0, 1.0, 0.0);
    mat4 m = groups[hit.group].to_group;
    vec3 og = (m * vec4(o, 1.0)).xyz;
    vec2 uv1 = slot_uv[3 * hit.tri + 1], uv2 = slot_uv[3 * hit.tri + 2];
    vec2 uv0 = slot_uv[3 * hit.tri];
    vec2 b = hit.uv;
    vec2 bx = plane_barycentrics(hit.tri, og, mat3(m) * d_dx);
    vec2 by = plane_barycentrics(hit.tri, og, mat3(m) * d_dy);
    vec2 uv = uv0 + b.x * (uv1 - uv0) + b.y * (uv2 - uv0);
    mat2 duv = mat2(uv1 - uv0, uv2 - uv0);
    vec2 ddx = duv * (bx - b), ddy = duv * (by - b);
    vec3 c = vec3(1.0);
    // a sampler array takes only dynamically uniform indices: the loop counter is one
    for (int i = 0; i < HIT_TEXTURES; ++i) {
        if (i == k) c = textureGrad(hit_textures[i], uv, ddx, ddy).rgb;
    }
    return vec4(c, 1.0);
#else
    return vec4(1.0, 1.0, 1.0, 0.0);
#endif
}
