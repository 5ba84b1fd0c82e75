#include "app/calibrate_command.h"

#include "capture/chessboard_calibration.h"

#include <cstdio>
#include <memory>
#include <sstream>

namespace sb::app {

namespace {

struct CalibrateOptions {
  std::string left, right, board = "9x6", out;
  ChessboardOptions chessboard;
};

void parse_board(const std::string& text, ChessboardOptions& o) {
  char x = 0;
  std::istringstream in(text);
  if (!(in >> o.inner_cols >> x >> o.inner_rows) || (x != 'x' && x != 'X') || !in.eof()) {
    throw CLI::ValidationError("--board", "'" + text + "' is not COLSxROWS of inner corners, e.g. 9x6");
  }
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = app.add_subcommand("calibrate", "Stereo calibration from chessboard image pairs");
  cmd->add_option("--left", o->left, "left (camera 0) images, a quoted pattern: 'DIR/left*.jpg'")->required();
  cmd->add_option("--right", o->right, "right (camera 1) images, paired with --left by sorted name")->required();
  cmd->add_option("--board", o->board, "inner corners, COLSxROWS")->capture_default_str();
  cmd->add_option("--square", o->chessboard.square_m, "edge of one square, meters")
      ->required()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--out", o->out, "calibration file to write (OpenCV YAML, the shot format's)")->required();
  cmd->callback([o] {
    parse_board(o->board, o->chessboard);
    const ChessboardCalibrationResult r =
        calibrate_chessboard(glob_files(o->left), glob_files(o->right), o->chessboard);
    for (const CalibrationPair& p : r.pairs) {
      if (p.used) {
        std::printf("  %s | %s: RMS %.3f px\n", p.left.filename().c_str(), p.right.filename().c_str(), p.rms_px);
      } else {
        std::printf("  %s | %s: rejected, %s\n", p.left.filename().c_str(), p.right.filename().c_str(),
                    p.rejected_because.c_str());
      }
    }
    std::printf("pairs used: %d of %zu\n", r.pairs_used, r.pairs.size());
    std::printf("mono RMS: camera 0 %.3f px, camera 1 %.3f px\n", r.mono_rms_px[0], r.mono_rms_px[1]);
    std::printf("stereo RMS (intrinsics fixed): %.3f px, baseline %.4f m\n", r.stereo_rms_px,
                r.calibration.baseline_m());
    for (const std::string& w : r.warnings) std::fprintf(stderr, "stickbend: warning: %s\n", w.c_str());
    write_stereo_calibration(o->out, r.calibration);
    std::printf("wrote %s\n", o->out.c_str());
  });
}

}  // namespace sb::app
