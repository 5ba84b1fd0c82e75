#include "benchmarks/shot_frames.h"

#include <unistd.h>

#include <cstdio>

#include "geometry/files.h"
#include "reconstruction/stereo.h"
#include "stick_template/procedural.h"
#include "synth/synthesize.h"

namespace sb::bench {

namespace fs = std::filesystem;

LoadedFrames load_frames(const fs::path& shot_dir, int count) {
  LoadedFrames f{open_shot(shot_dir), {}, {}};
  if (count > static_cast<int>(f.shot.frames.size()))
    throw FileError(shot_dir, "has " + std::to_string(f.shot.frames.size()) + " frames, fewer than the " +
                                  std::to_string(count) + " asked for (lower --frames/--warmup)");
  for (int k = 0; k < count; ++k) {
    const StereoPair pair = read_stereo_pair(f.shot, k);
    f.left.push_back(to_mono(pair.left));
    f.right.push_back(pair.right);
  }
  return f;
}

StickTemplate shot_template(const fs::path& shot_dir) {
  const fs::path own = shot_dir / "truth" / "template";
  return fs::exists(own) ? load_template(own) : build_template(make_procedural_stick(StickParams{})).stick;
}

fs::path synthesize_temporary_shot(int frames, const std::string& what) {
  const fs::path dir = fs::temp_directory_path() / ("stickbend-" + what + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  synth::SynthOptions options;
  options.frames = frames;
  options.samples_per_pixel = 1;
  std::printf("%s: synthesizing a %d-frame slap shot (1 sample per pixel) into %s\n", what.c_str(), frames,
              dir.string().c_str());
  std::fflush(stdout);
  synth::synthesize_shot(options, dir);
  return dir;
}

}  // namespace sb::bench
