#include "capture/shot_trigger.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace sb {

namespace {

cv::Mat small_grey(const cv::Mat& image) {
  if (image.empty()) return {};
  cv::Mat grey = image;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  cv::Mat small;
  cv::resize(grey, small, cv::Size(std::max(1, grey.cols / 4), std::max(1, grey.rows / 4)), 0, 0, cv::INTER_AREA);
  return small;
}

double changed_fraction_small(const cv::Mat& a, const cv::Mat& b, int level) {
  if (a.empty() || b.empty() || a.size() != b.size()) return 0;
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  return static_cast<double>(cv::countNonZero(diff > level)) / static_cast<double>(diff.total());
}

StereoPair copy_of(const StereoPair& p) { return {p.left.clone(), p.right.clone()}; }

}  // namespace

double changed_fraction(const cv::Mat& a, const cv::Mat& b, int level) {
  return changed_fraction_small(small_grey(a), small_grey(b), level);
}

ShotRecorder::ShotRecorder(double fps, ShotTriggerOptions options,
                           std::function<void(const std::string&, int)> on_trigger,
                           std::function<void(RecordedShot&&)> on_shot)
    : options_(options), on_trigger_(std::move(on_trigger)), on_shot_(std::move(on_shot)) {
  // At least one pair before the trigger: the first frame's motion mask needs a neighbour.
  pre_pairs_ = static_cast<std::size_t>(std::max(1.0, std::ceil(options.pretrigger_s * fps)));
  post_pairs_ = static_cast<std::size_t>(std::max(1.0, std::ceil(options.posttrigger_s * fps)));
}

void ShotRecorder::trigger(const std::string& why) {
  std::lock_guard lock(mutex_);
  if (requested_.empty()) requested_ = why;
}

StereoPair ShotRecorder::latest() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

void ShotRecorder::start_shot(const std::string& why, const FrameRecord& trigger_pair) {
  shot_ = RecordedShot{};
  shot_.trigger = why;
  shot_.triggered_at = std::chrono::system_clock::now();
  shot_.trigger_frame = static_cast<int>(ring_.size());
  const FrameRecord first = ring_.empty() ? trigger_pair : ring_.front().record;
  shot_t0_[0] = first.t0_ns;
  shot_t0_[1] = first.t1_ns;
  for (Kept& k : ring_) {
    k.record.index = static_cast<int>(shot_.frames.size());
    k.record.t0_ns -= shot_t0_[0];
    k.record.t1_ns -= shot_t0_[1];
    shot_.frames.push_back(k.record);
    shot_.pairs.push_back(std::move(k.pair));
  }
  ring_.clear();
  recorded_since_trigger_ = 0;
  recording_ = true;
  if (on_trigger_) on_trigger_(why, shot_.trigger_frame);
}

void ShotRecorder::hand_over() {
  recording_ = false;
  previous_small_ = cv::Mat();  // the next shot's motion is judged afresh
  still_pairs_ = 0;
  if (on_shot_) on_shot_(std::move(shot_));
  shot_ = RecordedShot{};
}

void ShotRecorder::add(const StereoPair& pair, std::int64_t t0_ns, std::int64_t t1_ns, bool dropped) {
  // The ring's slot is reused once this returns; the display shares the copy (never written).
  const StereoPair kept = copy_of(pair);
  std::string why;
  {
    std::lock_guard lock(mutex_);
    if (!dropped) latest_ = kept;
    if (!recording_) why.swap(requested_);
  }
  FrameRecord record{.index = 0, .t0_ns = t0_ns, .t1_ns = t1_ns, .dropped = dropped, .missing = false};
  if (!recording_) {
    const cv::Mat small = dropped ? cv::Mat() : small_grey(pair.left);
    const bool moved = !previous_small_.empty() && !small.empty() &&
                       changed_fraction_small(previous_small_, small, options_.motion_level) > options_.motion_fraction;
    // Motion triggers only out of a still scene: after a shot, the follow-through is no new one.
    if (why.empty() && options_.motion && moved && still_pairs_ >= pre_pairs_) why = "motion";
    // A dropped pair neither moves nor breaks the stillness: the next is judged against the last seen.
    if (!small.empty()) still_pairs_ = moved ? 0 : still_pairs_ + 1;
    if (!small.empty()) previous_small_ = small;
    if (why.empty()) {
      ring_.push_back({kept, record});
      while (ring_.size() > pre_pairs_) ring_.pop_front();
      return;
    }
    start_shot(why, record);
  }
  record.index = static_cast<int>(shot_.frames.size());
  record.t0_ns -= shot_t0_[0];
  record.t1_ns -= shot_t0_[1];
  shot_.frames.push_back(record);
  shot_.pairs.push_back(kept);
  shot_.last_frame_at = std::chrono::steady_clock::now();
  if (++recorded_since_trigger_ >= post_pairs_) hand_over();
}

void ShotRecorder::finish() {
  if (recording_) hand_over();
}

}  // namespace sb
