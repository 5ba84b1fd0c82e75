// calibration.yml through read_stereo_calibration (OpenCV FileStorage underneath).
#include "capture/stereo_calibration.h"
#include "fuzz_support.h"
#include "geometry/files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path path = sb::fuzz::scratch() / "calibration.yml";
  sb::fuzz::write_bytes(path, data, size);
  try {
    sb::read_stereo_calibration(path);
  } catch (const sb::FileError&) {
  }
  return 0;
}
