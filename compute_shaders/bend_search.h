// The bend search's coverage fits on the device (sb::GpuBendSearch; the reference is
// sb::search_bend, pipeline/bend_search.h), recorded after ICP's iterations in ICP's submission
// so that they start from the pose ICP ends on, which stays on the device:
//   bend_grid.comp: the frame's cloud hashed into BEND_GRID_CELLS buckets of cells as wide as
//     the first (widest) reach: counted by integer atomics, an exclusive scan in one workgroup,
//     then each point's index put in its bucket (by an atomic slot, so a bucket's order varies
//     from run to run; the search below ties to the lowest index, so its answer does not).
//   bend_search.comp, BEND_MODE_PREPARE: per shaft vertex of the shape ICP moved, whether it
//     faces the cameras (its one-ring's area-weighted normal, as sb::vertex_normals) and where
//     it and the straight template posed as the shape are (P x, P F t) lie.
//   bend_search.comp, BEND_MODE_PAIRS (a round per reach) and BEND_MODE_SCORE (after the
//     last): an invocation per (candidate, shaft vertex), the candidate's vertex paired with its
//     nearest cloud point within the reach (the 8 cells about it hold every point that near),
//     each workgroup's sums in a fixed tree order.
//   bend_search_fit.comp: a workgroup per candidate sums its workgroups' sums in a fixed order;
//     after a round its first lane moves the candidate's pose by the rigid fit of the pairs
//     (geometry/rigid_fit.cpp's Kabsch with Newton's polar iteration, in double) less its roll
//     about the shaft (the turn of the shaft alone, CloudCoverage::fit's no_roll_about), after
//     the score it stores the count and the score.
// What comes back: BEND_FIT_DOUBLES per candidate. The cloud, its grid and the pairs stay.
#ifndef SB_BEND_SEARCH_H
#define SB_BEND_SEARCH_H
#include "interface.h"
#include "surface_search.h"

SB_CONSTANT(BEND_WORKGROUP, 64)        // every kernel here; a power of two (tree reduction)
SB_CONSTANT(BEND_GRID_CELLS, 32768)    // buckets, a power of two: about one a cloud point
SB_CONSTANT(BEND_MAX_CANDIDATES, 64)   // the shape as it is and its scales
SB_CONSTANT(BEND_MAX_ROUNDS, 8)        // reaches

// bend_grid.comp
SB_CONSTANT(BEND_GRID_BINDING_CLOUD, 0)        // dvec4 per cloud point, camera frame
SB_CONSTANT(BEND_GRID_BINDING_PARAMETERS, 1)   // double[BEND_PARAMETER_DOUBLES]
SB_CONSTANT(BEND_GRID_BINDING_CURSORS, 2)      // uint per bucket: counts, then the next free slot
SB_CONSTANT(BEND_GRID_BINDING_STARTS, 3)       // uint per bucket + 1: where its points start
SB_CONSTANT(BEND_GRID_BINDING_POINTS, 4)       // uint per finite cloud point: indices by bucket
SB_CONSTANT(BEND_GRID_MODE_CLEAR, 0)   // an invocation a bucket
SB_CONSTANT(BEND_GRID_MODE_COUNT, 1)   // an invocation a point
SB_CONSTANT(BEND_GRID_MODE_SCAN, 2)    // one workgroup
SB_CONSTANT(BEND_GRID_MODE_FILL, 3)    // an invocation a point

// bend_search.comp
SB_CONSTANT(BEND_BINDING_CLOUD, 0)             // as above
SB_CONSTANT(BEND_BINDING_PARAMETERS, 1)
SB_CONSTANT(BEND_BINDING_STARTS, 2)
SB_CONSTANT(BEND_BINDING_POINTS, 3)
SB_CONSTANT(BEND_BINDING_SHAPE, 4)             // dvec4 per vertex: the shape before ICP's pose
SB_CONSTANT(BEND_BINDING_TRIANGLES, 5)         // uvec4 per triangle, as surface_correspondence.h
SB_CONSTANT(BEND_BINDING_RING_OFFSETS, 6)
SB_CONSTANT(BEND_BINDING_RING_TRIANGLES, 7)
SB_CONSTANT(BEND_BINDING_STRAIGHT, 8)          // dvec4 per vertex: the template, rest shape
SB_CONSTANT(BEND_BINDING_SHAFT, 9)             // uint per shaft vertex
SB_CONSTANT(BEND_BINDING_POSE, 10)             // POSE_DOUBLES at pose_offset: ICP's pose
SB_CONSTANT(BEND_BINDING_PREPARED, 11)         // 2 dvec4 per shaft vertex: (P x, facing), (P F t, 0)
SB_CONSTANT(BEND_BINDING_FITS, 12)             // double[BEND_FIT_DOUBLES] per candidate
SB_CONSTANT(BEND_BINDING_PARTIALS, 13)         // double[BEND_TERMS] per workgroup of a round

SB_CONSTANT(BEND_MODE_PREPARE, 0)
SB_CONSTANT(BEND_MODE_PAIRS, 1)
SB_CONSTANT(BEND_MODE_SCORE, 2)

// The parameters, set by the host: the cell's width (the first reach), F (the straight
// template onto the shape, POSE_DOUBLES), a point near the shape that the sums are taken about
// (so that 3 m from the camera they keep their digits), and the reaches.
SB_CONSTANT(BEND_PARAMETER_CELL, 0)
SB_CONSTANT(BEND_PARAMETER_STRAIGHT_POSE, 1)
SB_CONSTANT(BEND_PARAMETER_CENTRE, 13)
SB_CONSTANT(BEND_PARAMETER_REACHES, 16)
SB_CONSTANT(BEND_PARAMETER_SHAFT_DIRECTION, 24)  // the straight pose's, before ICP's: no roll about it
SB_CONSTANT(BEND_PARAMETER_DOUBLES, 27)

// Summed per workgroup: the pairs' count, their from and to points about the centre, and the
// 9 sums of to * from^T (row by row). In BEND_MODE_SCORE: covered, score, the facing vertices.
SB_CONSTANT(BEND_TERMS, 16)
SB_CONSTANT(BEND_TERM_FROM, 1)
SB_CONSTANT(BEND_TERM_TO, 4)
SB_CONSTANT(BEND_TERM_CROSS, 7)
SB_CONSTANT(BEND_TERM_COVERED, 0)
SB_CONSTANT(BEND_TERM_SCORE, 1)
SB_CONSTANT(BEND_TERM_FACING, 2)

// A candidate: its scale of the bend (set by the host), its pose so far (starting at the
// identity), and after the score what it covered, its score, the facing vertices, and the
// rounds whose cross-covariance the polar iteration could not take (the CPU reference then
// takes the SVD's rotation; here the pose stays).
SB_CONSTANT(BEND_FIT_SCALE, 0)
SB_CONSTANT(BEND_FIT_POSE, 1)
SB_CONSTANT(BEND_FIT_COVERED, 13)
SB_CONSTANT(BEND_FIT_SCORE, 14)
SB_CONSTANT(BEND_FIT_FACING, 15)
SB_CONSTANT(BEND_FIT_UNSOLVED, 16)
SB_CONSTANT(BEND_FIT_DOUBLES, 17)

// bend_shape.comp, an invocation per vertex: the shape the search chose (GpuBendSearch::result's),
// into a buffer of the stage that follows in the same submission. candidate_count 0: the search
// did not run, the shape is the one ICP moved, as it is.
SB_CONSTANT(BEND_SHAPE_BINDING_SHAPE, 0)       // dvec4 per vertex: the shape before ICP's pose
SB_CONSTANT(BEND_SHAPE_BINDING_STRAIGHT, 1)    // dvec4 per vertex: the template, rest shape
SB_CONSTANT(BEND_SHAPE_BINDING_PARAMETERS, 2)  // as bend_search.comp's
SB_CONSTANT(BEND_SHAPE_BINDING_POSE, 3)        // ICP's pose at pose_offset
SB_CONSTANT(BEND_SHAPE_BINDING_FITS, 4)        // the candidates' fits
SB_CONSTANT(BEND_SHAPE_BINDING_CHOSEN, 5)      // dvec4 per vertex: the shape chosen, w 0
SB_CONSTANT(BEND_SHAPE_BINDING_COUNT, 6)

SB_PUSH_CONSTANTS_BEGIN(BendSearchPush)
  uint mode;
  uint point_count;       // of the cloud
  uint vertex_count;      // of the shape
  uint shaft_count;       // shaft vertices
  uint candidate_count;
  uint groups_per_candidate;  // workgroups of bend_search.comp per candidate in a round
  uint round;             // the reach: BEND_PARAMETER_REACHES + round
  uint pose_offset;       // of ICP's pose in its buffer
SB_PUSH_CONSTANTS_END(BendSearchPush)

#endif
