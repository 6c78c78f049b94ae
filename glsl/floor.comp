#version 430
// Benchmark floor for stage 2: write every pixel of an N-layer r32ui array once and do
// nothing else. The dense stage (clear + reproject + hole fill) writes the same
// pixels, so its time over this pass's says how far it is from pure memory traffic.
layout(local_size_x = WG_X, local_size_y = 1, local_size_z = 1) in;
layout(r32ui, binding = FLOOR_IMAGE) writeonly uniform uimage2DArray floor_target;

void main() {
    ivec3 at = ivec3(gl_GlobalInvocationID);
    if (at.x >= VIEW_W) return;
    imageStore(floor_target, at, uvec4(uint(at.x) ^ (uint(at.y) << 11u)));
}
