// Past the trace list's capacity, which listed pixels are traced is chosen again, the same
// way whatever the order of the listing's atomics (stages/resolve.py TraceList): the
// listed pixels of the first dense rows (in v * H + y order) that fit, every one of them,
// so those rows are what they would be with no limit; the rest are filled after the trace
// (holefill.comp HOLEFILL_OVERFLOW) or keep their warped sample. edges.comp's first
// listing counts every pixel it lists (the trace list's dispatch.w); where that passes
// TRACE_CAPACITY, resolve.comp's RESOLVE_OVERFLOW step sizes two more runs of edges.comp:
// one counting the pixels it lists per row, then, after RESOLVE_CUT has chosen the rows,
// one listing again only the pixels of those rows. Elsewhere both runs have no
// workgroups. TRACE_ROWS: the dense rows, N x H.
layout(std430, binding = TRACE_OVERFLOW_BUFFER) buffer TraceOverflow {
    uvec4 relist_shape;      // the dispatch of edges.comp's listing (stages/resolve.py writes it every frame)
    uvec4 relist_dispatch;   // that of its two runs past the capacity: relist_shape there, else none
    uvec4 cut;               // x: pixels the first listing listed, y: the rows listed again (0 .. y - 1)
    uint row_counts[];       // [v * H + y]: the pixels listed in that dense row (the counting run)
};
