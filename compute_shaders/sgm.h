// Semi-global matching of a stereo pair, in four kernels that share this interface:
//   sgm_image.comp      rectification (bilinear, integer weights) and the census transform;
//   sgm_aggregate.comp  the path costs of one direction, added into the cost sums;
//   sgm_disparity.comp  winner-take-all left and right, then the left-right check and median;
//   sgm_cloud.comp      the point of each valid pixel, compacted in row-major order.
// The CPU reference (reconstruction/sgm.cpp) computes the same integer function up to the
// subpixel step, so both give the same integer disparities.
//
// Layouts: images are W x H, row-major. The region is the rectangle [x0, x0 + rw) x [y0, y0 + rh)
// of the rectified left image; disparity index k in [0, D) is the disparity dmin + k. The right
// image's columns that the region can match are [right_x0, right_x0 + right_w).
#ifndef SB_SGM_H
#define SB_SGM_H
#include "interface.h"

// Census: 5x5, each neighbour against the centre, 24 bits; a pair whose right pixel lies outside
// the right image costs the most.
SB_CONSTANT(SGM_CENSUS_BITS, 24)
SB_CONSTANT(SGM_MAX_DISPARITIES, 256)
// Bilinear weights in 1/32 pixel, as integers: the rectified grey levels are exact on both sides.
SB_CONSTANT(SGM_WEIGHT_BITS, 5)
// One workgroup a path line (a row or a column of the region); its invocations share the
// disparities, two a 32-bit word of the cost sums (16 bits each). The workgroup is the device's
// subgroup (its barriers are the cheapest), within these bounds.
SB_CONSTANT(SGM_AGGREGATE_MIN_WORKGROUP, 8)
SB_CONSTANT(SGM_AGGREGATE_MAX_WORKGROUP, 64)
SB_CONSTANT(SGM_INVALID, 0x80000000)  // int disparity index: no match

// sgm_image.comp
SB_CONSTANT(SGM_IMAGE_BINDING_RAW, 0)        // uint words, 4 pixels each: left image, then right
SB_CONSTANT(SGM_IMAGE_BINDING_MAPS, 1)       // vec2 per pixel: left map, then right map
SB_CONSTANT(SGM_IMAGE_BINDING_RECTIFIED, 2)  // uint per pixel: left, then right
SB_CONSTANT(SGM_IMAGE_BINDING_CENSUS, 3)     // uint per pixel: left, then right
SB_CONSTANT(SGM_MODE_RECTIFY, 0)  // items: 2 W H
SB_CONSTANT(SGM_MODE_CENSUS, 1)   // items: 2 W rh, the region's rows of both images

// sgm_aggregate.comp
SB_CONSTANT(SGM_AGGREGATE_BINDING_CENSUS, 0)
SB_CONSTANT(SGM_AGGREGATE_BINDING_SUMS, 1)  // uint per (region pixel, disparity pair)
SB_CONSTANT(SGM_PATH_LEFT_TO_RIGHT, 0)     // the first path writes the sums, the others add
SB_CONSTANT(SGM_PATH_RIGHT_TO_LEFT, 1)
SB_CONSTANT(SGM_PATH_TOP_TO_BOTTOM, 2)
SB_CONSTANT(SGM_PATH_BOTTOM_TO_TOP, 3)
SB_CONSTANT(SGM_PATH_DOWN_RIGHT, 4)  // the diagonals, with SgmOptions::paths = 8
SB_CONSTANT(SGM_PATH_DOWN_LEFT, 5)
SB_CONSTANT(SGM_PATH_UP_RIGHT, 6)
SB_CONSTANT(SGM_PATH_UP_LEFT, 7)
// A path's step along x and along y, -1, 0 or 1: two bits a path (the step + 1), path 0 lowest.
SB_CONSTANT(SGM_PATH_STEPS_X, 0x2252)  // 1 -1 0 0 1 -1 1 -1
SB_CONSTANT(SGM_PATH_STEPS_Y, 0x0a25)  // 0 0 1 -1 1 1 -1 -1
SB_INT_FUNCTION sgm_path_dx(int path) { return int((SGM_PATH_STEPS_X >> (2 * path)) & 3u) - 1; }
SB_INT_FUNCTION sgm_path_dy(int path) { return int((SGM_PATH_STEPS_Y >> (2 * path)) & 3u) - 1; }
// The lines of a path over a region rw x rh, every region pixel on exactly one: those entering
// at the region's first column (of the path's direction), one a row, then those entering at its
// first row, the corner already counted. Line `line` starts at (sgm_line_start_x, _y), region
// coordinates, and steps until it leaves the region.
SB_INT_FUNCTION sgm_path_line_count(int path, int rw, int rh) {
  const int dx = sgm_path_dx(path), dy = sgm_path_dy(path);
  return (dx != 0 ? rh : 0) + (dy != 0 ? rw : 0) - (dx != 0 && dy != 0 ? 1 : 0);
}
SB_INT_FUNCTION sgm_line_start_x(int path, int rw, int rh, int line) {
  const int dx = sgm_path_dx(path);
  if (dx != 0 && line < rh) return dx > 0 ? 0 : rw - 1;
  const int j = line - (dx != 0 ? rh - 1 : 0);
  return dx < 0 ? rw - 1 - j : j;
}
SB_INT_FUNCTION sgm_line_start_y(int path, int rh, int line) {
  if (sgm_path_dx(path) != 0 && line < rh) return line;
  return sgm_path_dy(path) > 0 ? 0 : rh - 1;
}

// sgm_disparity.comp
SB_CONSTANT(SGM_DISPARITY_BINDING_SUMS, 0)
SB_CONSTANT(SGM_DISPARITY_BINDING_LEFT_BEST, 1)   // int per region pixel: index k, or SGM_INVALID
SB_CONSTANT(SGM_DISPARITY_BINDING_SUBPIXEL, 2)    // float per region pixel: dmin + k + parabola
SB_CONSTANT(SGM_DISPARITY_BINDING_RIGHT_BEST, 3)  // int per right column in the region's rows
SB_CONSTANT(SGM_DISPARITY_BINDING_DISPARITY, 4)   // float per region pixel; NaN: none
SB_CONSTANT(SGM_MODE_SELECT_LEFT, 0)   // items: rw rh
SB_CONSTANT(SGM_MODE_SELECT_RIGHT, 1)  // items: right_w rh
SB_CONSTANT(SGM_MODE_FILTER, 2)        // items: rw rh

// sgm_cloud.comp
SB_CONSTANT(SGM_CLOUD_BINDING_DISPARITY, 0)
SB_CONSTANT(SGM_CLOUD_BINDING_MAPS, 1)
SB_CONSTANT(SGM_CLOUD_BINDING_CAMERA, 2)  // float: SGM_CAMERA_* below
SB_CONSTANT(SGM_CLOUD_BINDING_DENSE, 3)   // vec4 per region pixel: camera-0 point, w: SGM_POINT_*
SB_CONSTANT(SGM_CLOUD_BINDING_SLOTS, 4)   // uint per region pixel: its index among its row's points
// uint: rh counts of written points, rh offsets, their total, then rh counts of valid points
// (written or not) and their total: SGM_ROWS_* (rh) below.
SB_CONSTANT(SGM_CLOUD_BINDING_ROWS, 5)
SB_CONSTANT(SGM_CLOUD_BINDING_CLOUD, 6)   // uvec4 per point: xyz's float bits, the left pixel u | v << 16
// uint words of the motion mask (byte k of word w: left pixel 4w + k; 0 static), where
// SgmPush::gate is 1: only the points of moving pixels are written.
SB_CONSTANT(SGM_CLOUD_BINDING_MASK, 7)
SB_CONSTANT(SGM_POINT_NONE, 0)
SB_CONSTANT(SGM_POINT_WRITTEN, 1)
SB_CONSTANT(SGM_POINT_GATED, 2)  // valid, but its pixel is static
SB_CONSTANT(SGM_MODE_POINTS, 0)  // items: rw rh
SB_CONSTANT(SGM_MODE_ROWS, 1)    // items: rh
SB_CONSTANT(SGM_MODE_OFFSETS, 2) // items: 1
SB_CONSTANT(SGM_MODE_WRITE, 3)   // items: rw rh
#define SGM_ROWS_TOTAL(rh) (2u * (rh))
#define SGM_ROWS_VALID(rh) (2u * (rh) + 1u)
#define SGM_ROWS_VALID_TOTAL(rh) (3u * (rh) + 1u)
#define SGM_ROWS_WORDS(rh) (3u * (rh) + 2u)

// sgm_resident.comp: the written points as the GPU point stages read them (DeviceCloud: dvec4,
// xyz from the float point exactly, w 0). items: rw rh, those past the total return.
SB_CONSTANT(SGM_RESIDENT_BINDING_ROWS, 0)
SB_CONSTANT(SGM_RESIDENT_BINDING_CLOUD, 1)
SB_CONSTANT(SGM_RESIDENT_BINDING_POINTS, 2)

// The camera constants: Q's entries that reprojection uses (rectified X = u + Q03, Y = v + Q13,
// Z = Q23, W = Q32 d + Q33), rectified-to-camera-0 rotation R0^T row-major, the depth range.
SB_CONSTANT(SGM_CAMERA_Q03, 0)
SB_CONSTANT(SGM_CAMERA_Q13, 1)
SB_CONSTANT(SGM_CAMERA_Q23, 2)
SB_CONSTANT(SGM_CAMERA_Q32, 3)
SB_CONSTANT(SGM_CAMERA_Q33, 4)
SB_CONSTANT(SGM_CAMERA_ROTATION, 5)  // 9 floats
SB_CONSTANT(SGM_CAMERA_MIN_DEPTH, 14)
SB_CONSTANT(SGM_CAMERA_MAX_DEPTH, 15)  // <= 0: no depth clip
SB_CONSTANT(SGM_CAMERA_FLOATS, 16)

SB_PUSH_CONSTANTS_BEGIN(SgmPush)
  uint mode;
  uint width;
  uint height;
  uint x0;
  uint y0;
  uint rw;
  uint rh;
  int dmin;
  uint disparities;  // D
  uint pairs;        // ceil(D / 2)
  int right_x0;
  uint right_w;
  uint p1;           // penalty of a change of 1 in disparity along a path
  uint p2;           // penalty of a larger change
  uint uniqueness;   // percent: the best sum must beat the next outside +-1 by this much
  uint lr_max_diff;  // left-right check: largest difference of the integer disparities
  uint median;       // 1: 3x3 median of the valid disparities
  uint path;         // SGM_PATH_*
  uint gate;         // 1: sgm_cloud.comp writes only the points of moving pixels
  uint item_count;
SB_PUSH_CONSTANTS_END(SgmPush)

#endif
