// Two Aravis fake GigE Vision cameras, Aravis-Fake-CAM0 on 127.0.0.1 and Aravis-Fake-CAM1 on
// 127.0.0.2, that show a shot instead of the simulator's test pattern (the same in both, which
// processing refuses as one camera given twice): camera c's k-th frame of an acquisition is
// SHOT's camera c image of frame k - LEAD (frame 0 before, the last frame after), so a still
// scene comes first and the motion after. Free-running, as the simulator is.
//
//   fake_stick_cameras SHOT LEAD     (runs until SIGTERM or SIGINT)
//
// The frame is counted from the buffer's frame id, which each camera advances per frame it
// sends; live pairs free-running cameras by their counters from their first frames, so both
// cameras' k-th frames, paired, are the same instant of the shot. One acquisition per run:
// the count starts at a camera's first frame.
#include "capture/shot.h"

#include <arv.h>
#include <glib-unix.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace {

struct GObjectUnref {
  void operator()(void* object) const { g_object_unref(object); }
};
using FakeGvCamera = std::unique_ptr<ArvGvFakeCamera, GObjectUnref>;
using MainLoop = std::unique_ptr<GMainLoop, decltype(&g_main_loop_unref)>;

// What one camera shows; touched only by that camera's streaming thread.
struct Feed {
  int camera = 0;
  const std::vector<cv::Mat>* images = nullptr;  // the shot's, of this camera
  int lead = 0;
  std::optional<guint64> first_id;
  bool warned = false;
};

// Frame ids are 16 bits and skip 0 when they wrap.
guint64 frames_since(guint64 first, guint64 id) { return (id + 65535 - first) % 65535; }

void show_shot_frame(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat pixel_format) {
  Feed& feed = *static_cast<Feed*>(data);
  const guint64 id = arv_buffer_get_frame_id(buffer);
  if (!feed.first_id) feed.first_id = id;
  const cv::Mat& first = feed.images->front();
  if (pixel_format != ARV_PIXEL_FORMAT_MONO_8 || arv_buffer_get_image_width(buffer) != first.cols ||
      arv_buffer_get_image_height(buffer) != first.rows) {
    // Left as it was: the client sees a blank image, and this says why.
    if (!feed.warned)
      std::fprintf(stderr, "fake_stick_cameras: camera %d asked for %dx%d pixel format 0x%x; the shot is %dx%d Mono8\n",
                   feed.camera, arv_buffer_get_image_width(buffer), arv_buffer_get_image_height(buffer),
                   static_cast<unsigned>(pixel_format), first.cols, first.rows);
    feed.warned = true;
    return;
  }
  const long k = static_cast<long>(frames_since(*feed.first_id, id)) - feed.lead;
  const long last = static_cast<long>(feed.images->size()) - 1;
  const cv::Mat& image = (*feed.images)[static_cast<std::size_t>(k < 0 ? 0 : k > last ? last : k)];
  // The fake camera sends the buffer's whole payload, whatever size it records as received.
  std::memcpy(const_cast<void*>(arv_buffer_get_data(buffer, nullptr)), image.data, image.total());
}

gboolean quit(void* loop) {
  g_main_loop_quit(static_cast<GMainLoop*>(loop));
  return G_SOURCE_REMOVE;
}

int run(const std::string& shot_dir, int lead) {
  const sb::Shot shot = sb::open_shot(shot_dir);
  if (shot.info.pixel_format != sb::PixelFormat::mono8) {
    std::fprintf(stderr, "fake_stick_cameras: %s is not mono8\n", shot_dir.c_str());
    return 1;
  }
  std::vector<cv::Mat> images[2];
  for (int k = 0; k < static_cast<int>(shot.frames.size()); ++k) {
    const sb::StereoPair pair = sb::read_stereo_pair(shot, k);
    images[0].push_back(pair.left);
    images[1].push_back(pair.right);
  }
  if (images[0].empty()) {
    std::fprintf(stderr, "fake_stick_cameras: %s has no frame\n", shot_dir.c_str());
    return 1;
  }
  const char* interfaces[2] = {"127.0.0.1", "127.0.0.2"};
  const char* serials[2] = {"CAM0", "CAM1"};
  Feed feeds[2];
  FakeGvCamera cameras[2];
  for (int c = 0; c < 2; ++c) {
    cameras[c].reset(arv_gv_fake_camera_new_full(interfaces[c], serials[c], nullptr));
    if (!arv_gv_fake_camera_is_running(cameras[c].get())) {
      std::fprintf(stderr, "fake_stick_cameras: camera %d cannot listen on %s\n", c, interfaces[c]);
      return 1;
    }
    ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(cameras[c].get());
    // The shot's size as the default region; a client such as live sets its own.
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, static_cast<guint32>(shot.info.width));
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, static_cast<guint32>(shot.info.height));
    feeds[c].camera = c;
    feeds[c].images = &images[c];
    feeds[c].lead = lead;
    arv_fake_camera_set_fill_pattern(fake, show_shot_frame, &feeds[c]);
  }
  const MainLoop loop(g_main_loop_new(nullptr, FALSE), &g_main_loop_unref);
  g_unix_signal_add(SIGTERM, quit, loop.get());
  g_unix_signal_add(SIGINT, quit, loop.get());
  std::printf("fake_stick_cameras: Aravis-Fake-CAM0 and -CAM1 show %s (%zu frames after %d still)\n",
              shot_dir.c_str(), images[0].size(), lead);
  std::fflush(stdout);
  g_main_loop_run(loop.get());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: fake_stick_cameras SHOT LEAD_FRAMES\n");
    return 2;
  }
  try {
    return run(argv[1], std::atoi(argv[2]));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fake_stick_cameras: %s\n", e.what());
    return 1;
  }
}
