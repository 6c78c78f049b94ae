// The packed 32-bit depth key of the dense views (stage 2). From the high bits down:
//   depth bin  DEPTH_BITS  log-spaced view depth, DEPTH_MAX = background (nothing drawn)
//   rank       RANK_BITS   the reference's rank by distance to the target view (0 = nearest)
//   source x   X_BITS      the column of the reference pixel (its row is the target row)
// imageAtomicMin on the key keeps the nearest surface; equal depth bins go to the
// nearest reference, then the lowest source column, whatever the thread order.
// The widths come from hrtgl/stages/dense.py (key_layout) as defines.

#define X_MASK ((1u << X_BITS) - 1u)
#define RANK_MASK ((1u << RANK_BITS) - 1u)
#define DEPTH_MAX ((1u << DEPTH_BITS) - 1u)
#define EMPTY_KEY 0xFFFFFFFFu

uint depth_bin(float z, float near, float far) {
    float q = log(z / near) / log(far / near);
    return uint(clamp(q, 0.0, 1.0) * float(DEPTH_MAX - 1u));
}

uint make_key(uint dbin, uint rank, uint x) {
    return (dbin << (RANK_BITS + X_BITS)) | (rank << X_BITS) | x;
}

uint key_x(uint key) { return key & X_MASK; }
uint key_rank(uint key) { return (key >> X_BITS) & RANK_MASK; }
uint key_depth(uint key) { return key >> (RANK_BITS + X_BITS); }
