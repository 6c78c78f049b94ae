// A pass over a list, one invocation (or one workgroup) per entry, dispatched in rows of at
// most MAX_GROUPS workgroups (GL's least limit of a dispatch's x size): stages/common.py
// run_over_list, or an indirect dispatch a size step writes with in_rows (resolve.comp's
// RESOLVE_SIZE, emptyrows.comp's EMPTYROWS_SIZE).

// This invocation's entry.
uint list_invocation() {
    return (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
}

// This workgroup's entry (a pass with a workgroup per entry).
uint list_workgroup() {
    return gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
}

// The dispatch size of ``groups`` workgroups in rows of at most MAX_GROUPS (none for 0).
uvec3 in_rows(uint groups) {
    uint x = min(groups, uint(MAX_GROUPS));
    return uvec3(x, x == 0u ? 1u : (groups + x - 1u) / x, 1u);
}
