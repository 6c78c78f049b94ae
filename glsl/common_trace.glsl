// Traced dense pixels (--resolve trace: edges.comp lists them,
// resolve.comp traces them). Needs common_keys.glsl. A traced pixel's key has the source
// column X_MASK (no real reference column has it) and the hit's depth bin; its link holds
// its list slot, which also says where its G-buffer sample lies in the attribute array's
// layers past the references (TRACE_LAYERS of them, as large as a reference each).
bool key_traced(uint key) {
    return key_x(key) == X_MASK && key_depth(key) != DEPTH_MAX;
}

ivec3 traced_sample_at(uint slot, ivec2 ref_size_px) {
    int s = int(slot);
    int per_layer = ref_size_px.x * ref_size_px.y;
    return ivec3(s % ref_size_px.x, (s % per_layer) / ref_size_px.x, N_REFS + s / per_layer);
}
