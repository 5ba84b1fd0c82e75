// The armed loop's recorder (capture/shot_trigger.h) on scripted pairs: still frames kept in the
// pre-trigger ring, the shot starting at the first moving pair or a requested trigger, its
// post-trigger window, a stream that ends mid-shot, dropped pairs kept and marked; and the
// early bend peak (analysis/bend_peak.h) on angle sequences.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <vector>

#include "analysis/bend_peak.h"
#include "capture/shot_trigger.h"

namespace sb {
namespace {

constexpr double kFps = 100;  // 0.02 s pre-trigger: 2 pairs; 0.05 s post-trigger: 5 pairs

// A grey scene with sensor noise; from `moving_from` on, a bright bar that moves 8 pixels a pair.
StereoPair scene(int k, int moving_from) {
  cv::Mat image(120, 160, CV_8UC1, cv::Scalar(90));
  cv::Mat noise(image.size(), CV_8UC1);
  cv::randn(noise, 0, 3);
  image += noise;
  if (k >= moving_from) cv::rectangle(image, cv::Rect(10 + 8 * (k - moving_from), 20, 12, 80), cv::Scalar(230), -1);
  return {image, image.clone()};
}

struct Recorded {
  std::vector<RecordedShot> shots;
  std::vector<std::pair<std::string, int>> triggers;
};

ShotRecorder recorder(Recorded& r, ShotTriggerOptions o = {.pretrigger_s = 0.02, .posttrigger_s = 0.05}) {
  return ShotRecorder(
      kFps, o, [&r](const std::string& why, int before) { r.triggers.emplace_back(why, before); },
      [&r](RecordedShot&& s) { r.shots.push_back(std::move(s)); });
}

std::int64_t t_ns(int k) { return static_cast<std::int64_t>(k) * 10'000'000; }

TEST(ShotRecorder, StillFramesDoNotTriggerAndTheFirstMovingPairDoes) {
  Recorded r;
  ShotRecorder rec = recorder(r);
  for (int k = 0; k < 30; ++k) rec.add(scene(k, 20), t_ns(k), t_ns(k) + 40, false);
  ASSERT_EQ(r.triggers.size(), 1u);
  EXPECT_EQ(r.triggers[0].first, "motion");
  EXPECT_EQ(r.triggers[0].second, 2) << "the pre-trigger ring's two still pairs";
  ASSERT_EQ(r.shots.size(), 1u);
  const RecordedShot& s = r.shots[0];
  ASSERT_EQ(s.pairs.size(), 7u) << "2 before, the trigger pair and 4 more of the 5-pair window";
  EXPECT_EQ(s.trigger_frame, 2);
  // Pairs 18..24 of the stream, times from the shot's first pair.
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    EXPECT_EQ(s.frames[i].index, static_cast<int>(i));
    EXPECT_EQ(s.frames[i].t0_ns, static_cast<std::int64_t>(i) * 10'000'000);
    EXPECT_EQ(s.frames[i].t1_ns, static_cast<std::int64_t>(i) * 10'000'000);
  }
  EXPECT_GT(changed_fraction(s.pairs[2].left, s.pairs[1].left, 16), 0.002);
  EXPECT_LT(changed_fraction(s.pairs[1].left, s.pairs[0].left, 16), 0.002);
  EXPECT_FALSE(rec.recording()) << "armed again";
}

TEST(ShotRecorder, ADroppedPairWhereTheMotionStartsDoesNotHideIt) {
  Recorded r;
  ShotRecorder rec = recorder(r);
  for (int k = 0; k < 30; ++k) {
    StereoPair p = scene(k, 20);
    if (k == 20) p = {};
    rec.add(p, t_ns(k), t_ns(k), k == 20);
  }
  ASSERT_EQ(r.triggers.size(), 1u) << "the first moving pair after the dropped one triggers";
  ASSERT_EQ(r.shots.size(), 1u);
  EXPECT_TRUE(r.shots[0].frames[1].dropped) << "kept in the ring, marked";
}

TEST(ShotRecorder, ARequestedTriggerStartsAShotOnStillFramesAndTheNextShotIsArmed) {
  Recorded r;
  ShotTriggerOptions o{.pretrigger_s = 0.02, .posttrigger_s = 0.05, .motion = false};
  ShotRecorder rec = recorder(r, o);
  for (int k = 0; k < 40; ++k) {
    if (k == 5 || k == 20) rec.trigger(k == 5 ? "key" : "signal");
    rec.add(scene(k, 12), t_ns(k), t_ns(k), false);
  }
  ASSERT_EQ(r.shots.size(), 2u) << "motion triggers are off; the bar's motion does nothing";
  EXPECT_EQ(r.shots[0].trigger, "key");
  EXPECT_EQ(r.shots[1].trigger, "signal");
  EXPECT_EQ(r.shots[0].pairs.size(), 7u);
}

TEST(ShotRecorder, AStreamThatEndsMidShotHandsOverWhatItHasAndDroppedPairsStayMarked) {
  Recorded r;
  ShotRecorder rec = recorder(r);
  for (int k = 0; k < 13; ++k) {
    StereoPair p = scene(k, 10);
    const bool dropped = k == 11;
    if (dropped) p.right = cv::Mat();
    rec.add(p, t_ns(k), t_ns(k), dropped);
  }
  EXPECT_TRUE(rec.recording());
  EXPECT_TRUE(r.shots.empty());
  rec.finish();
  ASSERT_EQ(r.shots.size(), 1u);
  const RecordedShot& s = r.shots[0];
  ASSERT_EQ(s.pairs.size(), 5u) << "2 before, pairs 10 to 12";
  EXPECT_TRUE(s.frames[3].dropped);
  EXPECT_TRUE(s.pairs[3].right.empty());
  EXPECT_FALSE(s.frames[2].dropped || s.frames[4].dropped);
  EXPECT_FALSE(rec.recording());
}

TEST(BendPeakWatch, PassesOnceBothAnglesHaveFallenBelowTheirShareOfTheMaxima) {
  BendPeakWatch watch;
  const double ab[] = {0.5, 4, 9, 14, 15, 11.9, 9, 8.5, 3, 10};
  const double ac[] = {1, 6, 15, 24, 26, 25, 18, 15, 5, 20};
  int passed_at = -1;
  for (int k = 0; k < 10; ++k)
    if (watch.add(k, ab[k], ac[k])) passed_at = k;
  EXPECT_EQ(passed_at, 6) << "A-B below 12 at 5 already, A-C below 20.8 only from 6; once only";
  EXPECT_EQ(watch.peak().frame_ab, 4);
  EXPECT_EQ(watch.peak().frame_ac, 4);
  EXPECT_DOUBLE_EQ(watch.peak().angle_ab_deg, 15);
}

TEST(BendPeakWatch, ASmallWobbleIsNoPeak) {
  BendPeakWatch watch;
  for (int k = 0; k < 20; ++k) EXPECT_FALSE(watch.add(k, k % 2 ? 4.5 : 0.5, k % 2 ? 6 : 1));
  EXPECT_FALSE(watch.passed());
}

TEST(BendPeakWatch, FailedFramesAtTheEndsOrBesideThePeakMayHoldIt) {
  BendPeakWatch watch;
  // -1: the frame failed. A-C twice A-B, so that both maxima are at frame 5 (15 and 30 degrees).
  const double ab[] = {-1, 1, 5, 12, -1, 15, 9, -1, 4, -1};
  for (int k = 0; k < 10; ++k) {
    if (ab[k] < 0)
      watch.add_failed(k);
    else
      watch.add(k, ab[k], 2 * ab[k]);
  }
  // 0: the start; 4: beside 12 and 15 (80% of 15 is 12); 9: the end. Not 7, between 9 and 4.
  EXPECT_EQ(watch.failed_frames_that_may_hold_the_peak(), (std::vector<int>{0, 4, 9}));

  BendPeakWatch by_a_c;  // beside a frame whose A-B is far below its maximum, A-C within 80% of its own
  by_a_c.add(0, 1, 1);
  by_a_c.add(1, 10, 20);
  by_a_c.add(2, 2, 17);
  by_a_c.add_failed(3);
  by_a_c.add(4, 1, 1);
  EXPECT_EQ(by_a_c.failed_frames_that_may_hold_the_peak(), (std::vector<int>{3}));

  BendPeakWatch none_good;  // no maximum to doubt
  for (int k = 0; k < 3; ++k) none_good.add_failed(k);
  EXPECT_TRUE(none_good.failed_frames_that_may_hold_the_peak().empty());
}

}  // namespace
}  // namespace sb
