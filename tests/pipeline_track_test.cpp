// The track the next frame starts from: which shape and move it keeps across good, failed and
// skipped frames. CPU only, no shot.
#include "pipeline/frame_pipeline.h"

#include <gtest/gtest.h>

namespace {

using sb::RigidPose;
using sb::Track;
using sb::Vec3;

RigidPose a_move() {
  RigidPose pose;
  pose.translation = Vec3(0.11, -0.02, 0.01);  // a blade's move in a frame
  return pose;
}

TEST(Track, AGoodFrameSetsTheShapeAndTheMove) {
  Track track;
  EXPECT_TRUE(track.shape.empty()) << "the first frame aligns the template from scratch";
  track.good({{0, 0, 0}, {1, 0, 0}}, a_move());
  EXPECT_EQ(track.shape.size(), 2u);
  EXPECT_EQ(track.motion.translation, a_move().translation);
}

TEST(Track, ALostFrameKeepsTheLastGoodShapeAndForgetsTheMove) {
  Track track;
  track.good({{0, 0, 0}, {1, 0, 0}}, a_move());
  track.lost();
  EXPECT_EQ(track.shape.size(), 2u) << "the next frame restarts from the last good shape";
  EXPECT_TRUE(track.motion.translation.isZero());
}

// After a few lost frames in a row the stick is too far from the last good shape for ICP to
// find it: the next frame aligns from scratch. A good frame in between starts the count anew.
TEST(Track, LostFramesInARowRealignFromScratch) {
  Track track;
  track.good({{0, 0, 0}, {1, 0, 0}}, a_move());
  for (int k = 1; k < Track::kRealignAfterLostFrames; ++k) {
    track.lost();
    EXPECT_EQ(track.shape.size(), 2u) << k << " lost";
  }
  track.good({{0, 0, 0}, {1, 0, 0}}, a_move());
  for (int k = 1; k < Track::kRealignAfterLostFrames; ++k) track.lost();
  EXPECT_EQ(track.shape.size(), 2u) << "the good frame started the count again";
  track.lost();
  EXPECT_TRUE(track.shape.empty()) << Track::kRealignAfterLostFrames << " lost in a row: align from scratch";
  EXPECT_TRUE(track.motion.translation.isZero());
}

TEST(Track, AdvanceFollowsTheFrameResult) {
  Track track;
  sb::FrameResult r;
  r.ok = true;
  r.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  r.motion = a_move();
  track.advance(r);
  EXPECT_EQ(track.shape, r.positions);
  sb::FrameResult failed;
  failed.positions = {{5, 5, 5}};
  track.advance(failed);
  EXPECT_EQ(track.shape, r.positions) << "a failed frame's positions are not a shape to start from";
  EXPECT_TRUE(track.motion.translation.isZero());
}

}  // namespace
