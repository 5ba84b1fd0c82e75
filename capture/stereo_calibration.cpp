#include "capture/stereo_calibration.h"

#include "geometry/files.h"

#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include <cctype>
#include <cmath>
#include <fstream>

namespace sb {

namespace fs = std::filesystem;

namespace {

cv::Mat read_matrix(const cv::FileStorage& fs, const fs::path& path, const char* name, int rows,
                    int cols) {
  // Checked before OpenCV reads it: a damaged header can make OpenCV allocate gigabytes.
  const cv::FileNode node = fs[name];
  if (node.empty() || node.isNone()) throw FileError(path, std::string("calibration has no '") + name + "'");
  const cv::FileNode node_rows = node["rows"], node_cols = node["cols"], data = node["data"];
  if (!node.isMap() || !node_rows.isInt() || !node_cols.isInt() || !data.isSeq() || !node["dt"].isString())
    throw FileError(path, std::string("calibration '") + name + "' is not an !!opencv-matrix (rows, cols, dt, data)");
  const auto declared_rows = static_cast<long long>(static_cast<int>(node_rows));
  const auto declared_cols = static_cast<long long>(static_cast<int>(node_cols));
  if (declared_rows < 1 || declared_cols < 1 || declared_rows * declared_cols > 14 ||
      static_cast<long long>(data.size()) != declared_rows * declared_cols)
    throw FileError(path, std::string("calibration '") + name + "' is declared " + std::to_string(declared_rows) + "x" +
                              std::to_string(declared_cols) + " with " + std::to_string(data.size()) +
                              " values; calibration matrices have 1 to 14 values, as many as declared");
  cv::Mat m;
  node >> m;
  if (m.empty()) throw FileError(path, std::string("calibration has no '") + name + "'");
  if ((rows > 0 && m.rows != rows) || (cols > 0 && m.cols != cols)) {
    throw FileError(path, std::string("calibration '") + name + "' is " + std::to_string(m.rows) +
                              "x" + std::to_string(m.cols) + ", expected " + std::to_string(rows) +
                              "x" + std::to_string(cols));
  }
  m.convertTo(m, CV_64F);
  for (auto it = m.begin<double>(); it != m.end<double>(); ++it) {
    if (!std::isfinite(*it)) throw FileError(path, std::string("calibration '") + name + "' is not finite");
  }
  return m;
}

std::vector<double> read_distortion(const cv::FileStorage& fs, const fs::path& path, const char* name) {
  const cv::Mat d = read_matrix(fs, path, name, 0, 0);
  const std::size_t n = d.total();
  // The counts OpenCV's distortion models have; any other count is a mistake OpenCV asserts on.
  if ((d.rows != 1 && d.cols != 1) || (n != 4 && n != 5 && n != 8 && n != 12 && n != 14)) {
    throw FileError(path, std::string("calibration '") + name + "' has " + std::to_string(n) +
                              " coefficients; OpenCV's models have 4, 5, 8, 12 or 14, in one row");
  }
  return std::vector<double>(d.begin<double>(), d.end<double>());
}

// A pinhole camera matrix: positive focal lengths and the bottom row 0 0 1 (so invertible).
void check_camera_matrix(const Eigen::Matrix3d& K, const fs::path& path, const char* name) {
  if (!(K(0, 0) > 0) || !(K(1, 1) > 0)) {
    throw FileError(path, std::string("calibration '") + name + "' needs positive focal lengths, has fx = " +
                              std::to_string(K(0, 0)) + ", fy = " + std::to_string(K(1, 1)));
  }
  if (std::abs(K(1, 0)) > 1e-9 || std::abs(K(2, 0)) > 1e-9 || std::abs(K(2, 1)) > 1e-9 || std::abs(K(2, 2) - 1) > 1e-9) {
    throw FileError(path, std::string("calibration '") + name +
                              "' is not a camera matrix [fx s cx; 0 fy cy; 0 0 1]");
  }
}

// OpenCV 4.6's YAML parser loops forever on some damaged files (found by fuzzing: a tag or a
// list item where a field name belongs, at the start of a line). A calibration has its fields
// at the start of lines, "name: value" or "name: !!opencv-matrix": anything else there is refused.
void check_yaml_layout(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  bool body = false;
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!body) {
      body = line.rfind("---", 0) == 0;
      continue;
    }
    if (line.empty() || line[0] == ' ' || line[0] == '\t' || line[0] == '#') continue;
    std::size_t k = 0;
    while (k < line.size() && (std::isalnum(static_cast<unsigned char>(line[k])) || line[k] == '_')) ++k;
    if (k == 0 || k >= line.size() || line[k] != ':')
      throw FileError(path, "line " + std::to_string(n) + " is not \"name: value\" (a damaged calibration?)");
  }
}

StereoCalibration read_fields(const cv::FileStorage& storage, const fs::path& path) {
  StereoCalibration c;
  storage["image_width"] >> c.image_width;
  storage["image_height"] >> c.image_height;
  if (c.image_width <= 0 || c.image_height <= 0) {
    throw FileError(path, "calibration has no positive image_width and image_height");
  }
  cv::cv2eigen(read_matrix(storage, path, "K0", 3, 3), c.K0);
  cv::cv2eigen(read_matrix(storage, path, "K1", 3, 3), c.K1);
  cv::cv2eigen(read_matrix(storage, path, "R", 3, 3), c.R);
  Eigen::Matrix<double, 3, 1> t;
  cv::Mat tm = read_matrix(storage, path, "T", 0, 0);
  if (tm.total() != 3) throw FileError(path, "calibration 'T' needs 3 values");
  for (int i = 0; i < 3; ++i) t[i] = tm.at<double>(i);
  c.T = t;
  c.D0 = read_distortion(storage, path, "D0");
  c.D1 = read_distortion(storage, path, "D1");
  check_camera_matrix(c.K0, path, "K0");
  check_camera_matrix(c.K1, path, "K1");
  if ((c.R.transpose() * c.R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || c.R.determinant() < 0) {
    throw FileError(path, "calibration 'R' is not a rotation");
  }
  if (!(c.T.norm() > 1e-6)) throw FileError(path, "calibration 'T' is zero: the cameras need a baseline");
  return c;
}

}  // namespace

StereoCalibration read_stereo_calibration(const fs::path& path) {
  open_for_reading(path, "no such calibration file");  // a directory too is refused here
  std::error_code error;
  if (fs::file_size(path, error) == 0 && !error)
    throw FileError(path, "the calibration file is empty (write it again with `stickbend calibrate`, or copy the shot's)");
  check_yaml_layout(path);
  cv::FileStorage storage;
  // OpenCV's parser throws cv::Exception, and on some damaged files std::length_error or
  // std::bad_alloc: each becomes an error naming the file.
  try {
    storage.open(path.string(), cv::FileStorage::READ);
  } catch (const std::exception& e) {
    throw FileError(path, std::string("not a readable OpenCV YAML file: ") + e.what());
  }
  if (!storage.isOpened()) throw FileError(path, "not a readable OpenCV YAML file");
  try {
    return read_fields(storage, path);
  } catch (const FileError&) {
    throw;
  } catch (const std::exception& e) {
    throw FileError(path, std::string("not a readable OpenCV YAML calibration: ") + e.what());
  }
}

StereoCalibration placeholder_calibration(int width, int height) {
  StereoCalibration c;
  c.image_width = width;
  c.image_height = height;
  for (Eigen::Matrix3d* K : {&c.K0, &c.K1}) *K << width, 0, width / 2.0, 0, width, height / 2.0, 0, 0, 1;
  c.D0 = c.D1 = {0, 0, 0, 0, 0};
  c.T = Vec3(0.1, 0, 0);
  return c;
}

void write_stereo_calibration(const fs::path& path, const StereoCalibration& c) {
  // FileStorage writes by name; write next to the target, then rename, so no partial YAML stays.
  fs::path tmp = path;
  tmp += ".partial.yml";
  try {
    cv::FileStorage storage(tmp.string(), cv::FileStorage::WRITE);
    if (!storage.isOpened()) throw FileError(path, "cannot open for writing");
    cv::Mat K0, K1, R, T;
    cv::eigen2cv(c.K0, K0);
    cv::eigen2cv(c.K1, K1);
    cv::eigen2cv(c.R, R);
    cv::eigen2cv(Eigen::Matrix<double, 3, 1>(c.T), T);
    storage << "image_width" << c.image_width << "image_height" << c.image_height;
    storage << "K0" << K0 << "D0" << cv::Mat(c.D0, true).reshape(1, 1);
    storage << "K1" << K1 << "D1" << cv::Mat(c.D1, true).reshape(1, 1);
    storage << "R" << R << "T" << T;
    storage.release();
    fs::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

}  // namespace sb
