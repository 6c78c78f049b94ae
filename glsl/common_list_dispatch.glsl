// A pass over a list, one invocation per entry, dispatched in rows of at most MAX_GROUPS
// workgroups (GL's least limit of a dispatch's x size): stages/common.py run_over_list,
// or resolve.comp's RESOLVE_SIZE step for its indirect dispatch. This invocation's entry.
uint list_invocation() {
    return (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
}
