// The packed 32-bit depth key of the dense views (stage 2). From the high bits down:
//   depth bin  DEPTH_BITS  log-spaced view depth, DEPTH_MAX = background (nothing drawn)
//   reference  REF_BITS    which reference the sample comes from
//   source x   X_BITS      the column of the reference pixel (its row is the target row)
// imageAtomicMin on the key keeps the nearest surface; equal depth bins go to the
// lower reference index, then the lowest source column, whatever the thread order.
// (The target's nearest reference resolves in an image of its own: reproject.comp.)
// The widths come from hrtgl/stages/dense.py (key_layout) as defines.

#define X_MASK ((1u << X_BITS) - 1u)
#define REF_MASK ((1u << REF_BITS) - 1u)
#define DEPTH_MAX ((1u << DEPTH_BITS) - 1u)
#define EMPTY_KEY 0xFFFFFFFFu
// A background sample that the free-space test could not prove (freespace.comp): the
// background key with source column X_MASK, which no real sample has.
#define UNPROVEN_KEY ((DEPTH_MAX << (REF_BITS + X_BITS)) | X_MASK)

uint depth_bin(float z, float near, float far) {
    float q = log(z / near) / log(far / near);
    return uint(clamp(q, 0.0, 1.0) * float(DEPTH_MAX - 1u));
}

uint make_key(uint dbin, uint ref, uint x) {
    return (dbin << (REF_BITS + X_BITS)) | (ref << X_BITS) | x;
}

// The other references' key while stage 2 resolves them: rank by distance to the
// target view on top, so the nearest of them wins; the same bits otherwise.
uint make_ranked_key(uint rank, uint dbin, uint x) {
    return (rank << (DEPTH_BITS + X_BITS)) | (dbin << X_BITS) | x;
}

uint ranked_rank(uint key) { return key >> (DEPTH_BITS + X_BITS); }
uint ranked_depth(uint key) { return (key >> X_BITS) & DEPTH_MAX; }

uint key_x(uint key) { return key & X_MASK; }
int key_ref(uint key) { return int((key >> X_BITS) & REF_MASK); }
uint key_depth(uint key) { return key >> (REF_BITS + X_BITS); }

#ifdef SAME_SURFACE_BINS
// Is sample k nearer than sample of, by more than one surface's depth (SAME_SURFACE)?
bool in_front(uint k, uint of) {
    return k != EMPTY_KEY && int(key_depth(k)) + SAME_SURFACE_BINS < int(key_depth(of));
}

// ... farther than it, by more than that?
bool behind(uint k, uint of) {
    return k != EMPTY_KEY && int(key_depth(k)) > int(key_depth(of)) + SAME_SURFACE_BINS;
}
#endif
