// The acquisition core: one thread per camera moves buffers into a preallocated ring of pair
// slots (a copy, never a disk wait); a writer thread pairs them in trigger order, checks their
// timestamps and hands each pair to the writer (the shot on disk). Whatever is lost on the way
// (a frame the camera skipped, a damaged buffer, a full ring, timestamps that do not agree) is
// counted and becomes a `dropped` row, never a silent gap.
#pragma once

#include "capture/frame_source.h"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace sb {

struct AcquisitionOptions {
  int frames = 0;        // stop after this many pairs; 0: no limit
  double seconds = 0;    // stop after this long; 0: no limit
  int ring_pairs = 256;  // preallocated pair slots: how far the writer may fall behind
  // > 0: keep only the last `pretrigger_s` seconds (the ring holds that many pairs and the
  // oldest are overwritten) and write them when the capture stops.
  double pretrigger_s = 0;
  // A camera that delivers nothing for this long has stopped: the capture ends with an error.
  std::chrono::milliseconds camera_timeout{2000};
  // Synchronized cameras: a pair whose timestamps (each relative to its camera's first frame,
  // the first frames aligned by host time) differ by more than this many periods is unpaired.
  double pair_tolerance_periods = 0.25;
  // Set from outside (SIGINT, SIGUSR1, a key) to end the capture; what was captured is written.
  const std::atomic<bool>* stop = nullptr;
};

struct CameraCounts {
  int received = 0;    // buffers delivered, damaged ones included
  int incomplete = 0;  // buffers that arrived damaged
  int lost = 0;        // gaps in the camera's frame counter
  int unplaced = 0;    // damaged buffers whose counter could not be believed: their pair counts as lost
  int overflow = 0;    // frames that found the ring full (the writer fell behind)
};

struct DroppedPair {
  int index = 0;       // row of frames.csv
  std::string reason;  // "camera 1: missing packets", "ring full (camera 0, camera 1)", ...
};

struct AcquisitionReport {
  int pairs = 0;           // rows written, dropped ones included
  int pairs_complete = 0;  // rows with both images
  int pairs_dropped = 0;
  int unpaired = 0;  // dropped rows with one camera's image only, or timestamps that disagree
  CameraCounts cameras[2];
  std::vector<DroppedPair> dropped;
  int ring_pairs = 0;       // slots allocated
  int ring_high_water = 0;  // most slots in use at once
  double seconds = 0;       // from start to the last frame
  double acquired_pairs_per_s = 0;
  double written_pairs_per_s = 0;  // pairs / time the writer spent writing
  std::string stopped_because;
  std::string error;  // a camera that stopped, a write that failed; empty when none
};

// Writes one pair: images are empty for a camera whose frame is missing (only when dropped).
// Timestamps are relative to each camera's first frame. May throw: the capture then stops and
// the error is reported, with everything written before it kept.
using PairWriter = std::function<void(const StereoPair& pair, std::int64_t t0_ns, std::int64_t t1_ns, bool dropped)>;

// Runs the capture until the frame count, the duration, `stop`, or a fault ends it.
AcquisitionReport acquire_pairs(FrameSource& source, const AcquisitionOptions& options, const PairWriter& write);

}  // namespace sb
