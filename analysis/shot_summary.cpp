#include "analysis/shot_summary.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <set>
#include <sstream>

#include "analysis/bend_peak.h"
#include "analysis/plot.h"
#include "capture/shot.h"
#include "geometry/files.h"
#include "geometry/json_errors.h"

namespace sb {

namespace fs = std::filesystem;
using json = nlohmann::json;

const char* to_string(ResultStatus status) {
  switch (status) {
    case ResultStatus::complete: return "complete";
    case ResultStatus::incomplete: return "incomplete";
    case ResultStatus::failed: return "failed";
  }
  return "failed";
}

namespace {

void keep_peak(std::optional<ShotPeak>& peak, const json& frame, const char* key) {
  const auto value = frame.find(key);
  if (value == frame.end() || !value->is_number()) return;
  // Strictly larger, so the first frame of a tie is the peak, as in report.json's maxima.
  if (!peak || value->get<double>() > peak->value)
    peak = ShotPeak{value->get<double>(), frame.at("frame").get<int>(), frame.at("time_s").get<double>()};
}

void read_report(const json& report, ShotSummary& s) {
  if (report.value("format", "") != "stickbend-result")
    throw std::runtime_error("is not a stickbend result (its \"format\" is not \"stickbend-result\")");
  if (const auto shot = report.find("shot"); shot != report.end() && shot->is_string())
    s.shot = fs::path(shot->get<std::string>()).filename().string();
  s.backend = report.value("backend", "");
  if (const auto labels = report.find("labels"); labels != report.end() && labels->is_object())
    for (const auto& [key, value] : labels->items()) s.labels[key] = value.is_string() ? value.get<std::string>() : value.dump();
  const json& frames = report.at("frames");
  std::string first_failure;
  int graded = 0, doubtful = 0, ms_frames = 0;
  double ms_sum = 0;
  BendPeakWatch peak;
  for (const json& f : frames) {
    ++s.frames;
    if (const auto q = f.find("quality"); q != f.end()) {
      ++graded;
      doubtful += *q == "doubtful";
    }
    if (const auto ms = f.find("ms"); ms != f.end() && ms->contains("total") && ms->at("total").is_number()) {
      ms_sum += ms->at("total").get<double>();
      ++ms_frames;
    }
    if (!f.at("ok").get<bool>()) {
      ++s.failed_frames;
      if (first_failure.empty())
        first_failure = "frame " + std::to_string(f.at("frame").get<int>()) + ": " + f.value("failure", "");
      peak.add_failed(f.at("frame").get<int>());
      continue;
    }
    keep_peak(s.max_ab_deg, f, "angle_ab_deg");
    keep_peak(s.max_ac_deg, f, "angle_ac_deg");
    keep_peak(s.tip_deflection_mm, f, "tip_deflection_mm");
    s.track.push_back({f.at("frame").get<int>(), f.at("time_s").get<double>(), f.at("angle_ab_deg").get<double>(),
                       f.at("angle_ac_deg").get<double>()});
    peak.add(s.track.back().frame, s.track.back().angle_ab_deg, s.track.back().angle_ac_deg);
  }
  s.peak_may_be_in_failed_frames = peak.failed_frames_that_may_hold_the_peak();
  if (graded > 0) s.doubtful_frames = doubtful;
  if (ms_frames > 0) s.mean_ms_per_frame = ms_sum / ms_frames;
  if (!report.value("complete", false)) {
    s.status = ResultStatus::incomplete;
    std::string of;
    if (const auto range = report.find("frame_range"); range != report.end() && range->is_array() && range->size() == 2)
      of = " of " + std::to_string(range->at(1).get<int>() - range->at(0).get<int>());
    s.problem = "report.json is not final (the run was interrupted, or still runs): " + std::to_string(s.frames) + of +
                " frames processed";
  } else if (s.track.empty()) {
    s.status = ResultStatus::failed;
    s.problem = s.frames == 0 ? "no frame processed"
                              : "every one of the " + std::to_string(s.frames) + " frames failed (" + first_failure + ")";
  } else {
    s.status = ResultStatus::complete;
  }
}

std::string csv_cell(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::string label_of(const ShotSummary& s, const std::string& key) {
  const auto it = s.labels.find(key);
  return it == s.labels.end() ? std::string() : it->second;
}

const char* const kLabelColumns[] = {"player", "stick", "preset"};

// A row that cannot be trusted is shown failed with its reason, never half-read as good.
ShotSummary failed_row(const ShotSummary& read, const std::string& why) {
  ShotSummary s;
  s.result = read.result;
  s.shot = read.shot;
  s.problem = "report.json: " + why;
  return s;
}

}  // namespace

ShotSummary summarize_result(const fs::path& result_dir) {
  ShotSummary s;
  s.result = result_dir;
  s.shot = result_dir.filename().empty() ? result_dir.parent_path().filename().string()
                                         : result_dir.filename().string();
  const fs::path report_path = result_dir / "report.json";
  std::error_code error;
  if (!fs::is_directory(result_dir, error)) {
    s.problem = fs::exists(result_dir, error) ? "is a file, not a result directory" : "no such result directory";
    return s;
  }
  if (!fs::exists(report_path, error)) {
    s.problem = "no report.json: the run stopped before its first frame (see its log)";
    return s;
  }
  try {
    std::ifstream in = open_for_reading(report_path);
    const json report = json::parse(in);
    read_report(report, s);
    // A result someone has since thinned is not the one its report describes.
    if (s.status == ResultStatus::complete) {
      std::vector<std::string> missing;
      for (const BendSample& p : s.track)
        if (const fs::path mesh = fs::path("meshes") / frame_file_name(p.frame, ".ply"); !fs::exists(result_dir / mesh, error))
          missing.push_back(mesh.string());
      if (!missing.empty()) {
        s.status = ResultStatus::incomplete;
        s.problem = std::to_string(missing.size()) + " of the " + std::to_string(s.track.size()) +
                    " reconstructed frames' meshes are missing (" + missing.front() +
                    (missing.size() > 1 ? ", ..." : "") + "): files were removed after the run";
      }
    }
  } catch (const nlohmann::json::exception& e) {
    s = failed_row(s, is_json_parse_error(e) ? json_problem(e)
                                                : "not a stickbend report, or another version's (" + json_problem(e) + ")");
  } catch (const std::exception& e) {
    s = failed_row(s, e.what());
  }
  return s;
}

void write_summary_csv(const fs::path& path, const std::vector<ShotSummary>& shots) {
  std::ostringstream out;
  out.precision(10);
  out << "shot,player,stick,preset,status,frames,failed_frames,doubtful_frames,max_ab_deg,max_ab_frame,max_ab_time_s,"
         "max_ac_deg,max_ac_frame,max_ac_time_s,peak_tip_deflection_mm,peak_tip_frame,mean_ms_per_frame,backend,result,"
         "problem,peak_may_be_in_failed_frames\n";
  const auto peak = [&](const std::optional<ShotPeak>& p, bool with_time) {
    if (!p) {
      out << (with_time ? ",,," : ",,");
      return;
    }
    out << p->value << ',' << p->frame << ',';
    if (with_time) out << p->time_s << ',';
  };
  for (const ShotSummary& s : shots) {
    out << csv_cell(s.shot) << ',';
    for (const char* key : kLabelColumns) out << csv_cell(label_of(s, key)) << ',';
    out << to_string(s.status) << ',' << s.frames << ',' << s.failed_frames << ',';
    if (s.doubtful_frames) out << *s.doubtful_frames;
    out << ',';
    peak(s.max_ab_deg, true);
    peak(s.max_ac_deg, true);
    peak(s.tip_deflection_mm, false);
    if (s.mean_ms_per_frame) out << *s.mean_ms_per_frame;
    out << ',' << csv_cell(s.backend) << ',' << csv_cell(s.result.string()) << ',' << csv_cell(s.problem) << ','
        << s.peak_may_be_in_failed_frames.size() << '\n';
  }
  write_file_atomically(path, [&](std::ostream& file) { file << out.str(); }, false);
}

void write_summary_json(const fs::path& path, const std::vector<ShotSummary>& shots) {
  const auto peak = [](const std::optional<ShotPeak>& p) {
    return p ? json{{"value", p->value}, {"frame", p->frame}, {"time_s", p->time_s}} : json(nullptr);
  };
  json rows = json::array();
  for (const ShotSummary& s : shots)
    rows.push_back({{"shot", s.shot},
                    {"result", s.result.string()},
                    {"status", to_string(s.status)},
                    {"problem", s.problem},
                    {"labels", s.labels},
                    {"backend", s.backend},
                    {"frames", s.frames},
                    {"failed_frames", s.failed_frames},
                    {"doubtful_frames", s.doubtful_frames ? json(*s.doubtful_frames) : json(nullptr)},
                    {"max_ab_deg", peak(s.max_ab_deg)},
                    {"max_ac_deg", peak(s.max_ac_deg)},
                    {"peak_may_be_in_failed_frames", s.peak_may_be_in_failed_frames},
                    {"peak_tip_deflection_mm", peak(s.tip_deflection_mm)},
                    {"mean_ms_per_frame", s.mean_ms_per_frame ? json(*s.mean_ms_per_frame) : json(nullptr)}});
  const json summary = {{"format", "stickbend-summary"}, {"version", 1}, {"shots", rows}};
  write_file_atomically(path, [&](std::ostream& file) { file << summary.dump(2) << '\n'; }, false);
}

void write_summary_plot(const fs::path& path, const std::vector<ShotSummary>& shots, const std::string& group_by) {
  const int width = 1400, height = 560;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  static const cv::Scalar palette[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44},  {40, 39, 214},   {189, 103, 148},
                                       {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};
  const auto colour = [&](std::size_t i) { return palette[i % std::size(palette)]; };

  // Left: A-C over time, one line a shot.
  plot::Axes track{{70, 50, 760, 440}, 0, 1e-3, 0, 1};
  for (const ShotSummary& s : shots)
    for (const BendSample& b : s.track) {
      track.x1 = std::max(track.x1, b.time_s);
      track.y1 = std::max({track.y1, b.angle_ac_deg, b.angle_ab_deg});
    }
  track.y1 = plot::round_up(track.y1, 5.0);
  plot::text(image, "A-C bend angle (deg) over time (ms), one line a shot", {70, 30}, plot::kInk, 0.6);
  track.draw(image, 5.0, "%.0f", 5, 1000.0, "%.1f");
  for (std::size_t i = 0; i < shots.size(); ++i) {
    const std::vector<BendSample>& t = shots[i].track;
    for (std::size_t k = 1; k < t.size(); ++k)
      if (t[k].frame == t[k - 1].frame + 1)
        cv::line(image, track.at(t[k - 1].time_s, t[k - 1].angle_ac_deg), track.at(t[k].time_s, t[k].angle_ac_deg),
                 colour(i), 2, cv::LINE_AA);
    if (t.size() == 1) cv::circle(image, track.at(t[0].time_s, t[0].angle_ac_deg), 3, colour(i), cv::FILLED);
  }
  constexpr std::size_t kLegendRows = 14;
  for (std::size_t i = 0; i < shots.size() && i <= kLegendRows; ++i) {
    const cv::Point at(track.area.x + 10, track.area.y + 20 + 18 * static_cast<int>(i));
    if (i == kLegendRows) {
      plot::text(image, "... and " + std::to_string(shots.size() - kLegendRows) + " more", at, plot::kInk, 0.45);
      break;
    }
    const ShotSummary& s = shots[i];
    const std::string note = s.status == ResultStatus::complete ? "" : std::string(" (") + to_string(s.status) + ")";
    cv::line(image, at + cv::Point(0, -5), at + cv::Point(18, -5), colour(i), 2);
    plot::text(image, s.shot + note, at + cv::Point(24, 0), colour(i), 0.45);
  }

  // Right: the maxima, a column per value of the grouping label.
  std::vector<std::string> groups;
  for (const ShotSummary& s : shots) {
    const std::string g = label_of(s, group_by).empty() ? "(none)" : label_of(s, group_by);
    if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
  }
  std::sort(groups.begin(), groups.end());
  plot::Axes maxima{{960, 50, 400, 440}, 0, static_cast<double>(std::max<std::size_t>(groups.size(), 1)), 0, track.y1};
  plot::text(image, "maxima (deg) by " + group_by + ": filled A-C, open A-B", {900, 30}, plot::kInk, 0.6);
  maxima.draw(image, 5.0, "%.0f", 0, 1.0, "");
  for (std::size_t g = 0; g < groups.size(); ++g) {
    std::vector<std::size_t> members;
    for (std::size_t i = 0; i < shots.size(); ++i) {
      const std::string label = label_of(shots[i], group_by).empty() ? "(none)" : label_of(shots[i], group_by);
      if (label == groups[g]) members.push_back(i);
    }
    const double spread = std::min(0.6 / static_cast<double>(members.size()), 0.15);
    for (std::size_t j = 0; j < members.size(); ++j) {
      const ShotSummary& s = shots[members[j]];
      const double x = static_cast<double>(g) + 0.5 + (static_cast<double>(j) - 0.5 * (static_cast<double>(members.size()) - 1.0)) * spread;
      if (s.max_ac_deg) cv::circle(image, maxima.at(x, s.max_ac_deg->value), 6, colour(members[j]), cv::FILLED, cv::LINE_AA);
      if (s.max_ab_deg) cv::circle(image, maxima.at(x, s.max_ab_deg->value), 6, colour(members[j]), 2, cv::LINE_AA);
    }
    int baseline = 0;
    const cv::Size size = cv::getTextSize(groups[g], cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, &baseline);
    plot::text(image, groups[g], maxima.at(static_cast<double>(g) + 0.5, 0) + cv::Point(-size.width / 2, 22), plot::kInk);
  }
  plot::write_png(path.string(), image);
}

}  // namespace sb
