// shot.json and frames.csv through open_shot, in a shot directory that is valid but for the
// fuzzed file. Built twice, with STICKBEND_FUZZ_FILE "shot.json" or "frames.csv".
#include "capture/shot.h"
#include "fuzz_support.h"

#include <stdexcept>

namespace {

// A valid two-frame 8x6 shot, made once; the fuzzed file replaces one of its files.
const std::filesystem::path& valid_shot() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = sb::fuzz::scratch() / "shot";
    sb::ShotInfo info;
    info.width = 8;
    info.height = 6;
    sb::ShotWriter writer(d, info, sb::placeholder_calibration(8, 6), true);
    const sb::StereoPair pair{cv::Mat(6, 8, CV_8UC1, cv::Scalar(9)), cv::Mat(6, 8, CV_8UC1, cv::Scalar(7))};
    writer.write_frame(pair, 0, 40);
    writer.write_frame(pair, 3636363, 3636403);
    writer.finish();
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path& dir = valid_shot();
  const std::filesystem::path file = dir / STICKBEND_FUZZ_FILE;
  static const std::string original = [&] {
    std::ifstream in(file, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }();
  sb::fuzz::write_bytes(file, data, size);
  try {
    const sb::Shot shot = sb::open_shot(dir);
    for (std::size_t k = 0; k < shot.frames.size() && k < 4; ++k) {
      try {
        sb::read_stereo_pair(shot, static_cast<int>(k));
      } catch (const sb::FrameError&) {
      }
    }
  } catch (const sb::FileError&) {
  }
  sb::fuzz::write_bytes(file, reinterpret_cast<const std::uint8_t*>(original.data()), original.size());
  return 0;
}
