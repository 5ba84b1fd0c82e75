// The 1D launch convention of sb::gpu::Batch::dispatch_1d. The workgroup size is specialization
// constant 0 (set per pipeline; never assume a subgroup size). More than 65,535 workgroups wrap
// into gl_WorkGroupID.y, so the linear index may run past the item count: always bounds-check.
#ifndef SB_GRID_GLSL
#define SB_GRID_GLSL

layout(local_size_x_id = 0) in;

uint sb_workgroup_index() { return gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x; }

uint sb_global_index() { return sb_workgroup_index() * gl_WorkGroupSize.x + gl_LocalInvocationID.x; }

#endif
