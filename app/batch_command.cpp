#include "app/batch_command.h"

#include "app/summary_command.h"
#include "geometry/files.h"
#include "geometry/parallel.h"
#include "geometry/subprocess.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <thread>

namespace sb::app {

namespace fs = std::filesystem;

std::string batch_result_name(int index, const fs::path& shot) {
  char number[16];
  std::snprintf(number, sizeof number, "%04d-", index);
  return number + fs::weakly_canonical(fs::absolute(shot)).filename().string();
}

namespace {

struct Job {
  std::string name;   // the result directory's name under --out
  fs::path shot;
  bool done = false;  // --resume: its result is complete already
};

// Exit status and signal of each job, by its line in jobs.tsv (1 up), from parallel's job log.
std::map<int, ProgramRun> read_job_log(const fs::path& path) {
  std::map<int, ProgramRun> runs;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // Seq Host Starttime JobRuntime Send Receive Exitval Signal Command
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::vector<std::string> f;
    for (std::string cell; f.size() < 8 && std::getline(fields, cell, '\t');) f.push_back(cell);
    if (f.size() < 8) continue;
    try {
      ProgramRun run;
      run.exit_code = std::stoi(f[6]);
      run.signal = std::stoi(f[7]);
      runs[std::stoi(f[0])] = run;
    } catch (const std::exception&) {
      // A line parallel did not finish (killed mid-write): that job counts as not run.
    }
  }
  return runs;
}

}  // namespace

void add_batch_command(CLI::App& app, const std::string& device) {
  struct Args {
    std::vector<std::string> shots;
    std::string out, template_dir, backend = "cpu", group_by = "preset", stereo = "auto", bend_solver = "auto";
    int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    bool procedural = false, resume = false, no_final_alignment = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("batch", "Process many shots on this machine through GNU parallel, then summarize");
  cmd->footer(
      "Each shot is one 'stickbend process' job; its result goes to OUT/NNNN-NAME (NNNN: its place in the\n"
      "list, NAME: the shot directory's name) and its log to OUT/logs/NNNN-NAME.log. Then 'stickbend summary'\n"
      "over all of them writes OUT/summary.{csv,json,png}. A shot that fails does not stop the others.\n"
      "Without --template or --procedural each shot's own template is used (shot.json \"template\"), as by process.\n"
      "Exit status: 0 when every shot was processed; 3 when any failed (listed, with its log); 1 on an error\n"
      "in the options or --out; 100 and up for a command line CLI11 rejects.");
  cmd->add_option("SHOT", args->shots, "shot directories, in a fixed order (--resume needs the same)")->required();
  cmd->add_option("--out", args->out, "batch directory: one result directory a shot, logs/, summary.*")->required();
  cmd->add_option("--jobs,-j", args->jobs, "shots processed at once")->check(CLI::Range(1, 1024))->capture_default_str();
  cmd->add_flag("--resume", args->resume,
                "finish an interrupted batch in the same --out: skip complete results, resume the others");
  auto* tmpl = cmd->add_option("--template", args->template_dir, "template bundle for every shot")
                   ->check(CLI::ExistingDirectory);
  auto* proc = cmd->add_flag("--procedural", args->procedural, "the built-in procedural stick for every shot");
  tmpl->excludes(proc);
  cmd->add_option("--backend", args->backend, "cpu or gpu, as for process")
      ->check(CLI::IsMember({"cpu", "gpu"}))
      ->capture_default_str();
  cmd->add_option("--bend-solver", args->bend_solver, "as for process")
      ->check(CLI::IsMember({"auto", "cpu", "gpu"}))
      ->capture_default_str();
  cmd->add_option("--stereo", args->stereo, "as for process")
      ->check(CLI::IsMember({"auto", "sgbm", "sgm"}))
      ->capture_default_str();
  cmd->add_flag("--no-final-alignment", args->no_final_alignment, "as for process");
  cmd->add_option("--group-by", args->group_by, "the label that groups the maxima in summary.png")->capture_default_str();
  cmd->callback([args, &device] {
    const fs::path out = args->out;
    const fs::path logs = out / "logs";
    std::vector<Job> jobs;
    for (std::size_t i = 0; i < args->shots.size(); ++i) {
      const std::string& shot = args->shots[i];
      if (shot.find_first_of("\t\n") != std::string::npos)
        throw CLI::ValidationError("SHOT", "'" + shot + "': a shot path with a tab or a newline cannot be batched");
      jobs.push_back({batch_result_name(static_cast<int>(i) + 1, shot), fs::weakly_canonical(fs::absolute(shot)), false});
    }
    // An earlier batch's results are finished or resumed, never mixed into silently.
    for (Job& job : jobs) {
      const fs::path result = out / job.name;
      if (!fs::exists(result / "report.json")) continue;
      if (!args->resume)
        throw FileError(result, "holds a result of an earlier batch: pass --resume to finish the unfinished shots, "
                                "or choose a new --out");
      std::ifstream in(result / "report.json");
      const nlohmann::json report = nlohmann::json::parse(in, nullptr, false);
      const std::string was = report.is_object() ? report.value("shot", "") : "";
      if (!was.empty() && fs::weakly_canonical(was) != fs::weakly_canonical(job.shot))
        throw FileError(result, "is the result of the shot " + was + ", not " + job.shot.string() +
                                    ": give the shots in the order of the first run");
      job.done = report.is_object() && report.value("complete", false);
    }
    // GNU parallel must be there before anything is written.
    const std::string parallel_hint = " (batch needs GNU parallel: Debian's package parallel, or scripts/install-deps.sh)";
    if (const ProgramRun check = run_program({"parallel", "--version"}, "/dev/null"); !check.succeeded())
      throw std::runtime_error(check.describe() + parallel_hint);
    const DirectoryLock one_batch(logs);  // a second batch into this --out would mix its jobs with ours

    std::ostringstream list;
    std::vector<const Job*> to_run;
    for (const Job& job : jobs) {
      if (job.done) continue;
      list << job.name << '\t' << job.shot.string() << '\n';
      to_run.push_back(&job);
    }
    const fs::path list_path = logs / "jobs.tsv", job_log = logs / "joblog.tsv";
    write_file_atomically(list_path, [&](std::ostream& file) { file << list.str(); }, false);
    const auto skipped = std::count_if(jobs.begin(), jobs.end(), [](const Job& j) { return j.done; });
    std::printf("batch: %zu %s: %zu to process, %ld complete already, %d at a time; logs in %s\n", jobs.size(),
                jobs.size() == 1 ? "shot" : "shots", to_run.size(), static_cast<long>(skipped), args->jobs, logs.string().c_str());
    std::fflush(stdout);

    std::map<int, ProgramRun> runs;
    if (!to_run.empty()) {
      // Each job's output goes to the end of its log (a resumed shot keeps its earlier runs' lines);
      // parallel prints one line a finished shot.
      std::vector<std::string> command = {
          "parallel", "--will-cite", "--jobs", std::to_string(args->jobs), "--colsep", "\t", "--joblog",
          job_log.string(), "-q", "sh", "-c",
          "log=$1; name=$2; shift 2; echo \"batch: $(date -Is): $*\" >>\"$log\"; \"$@\" >>\"$log\" 2>&1; status=$?; "
          "echo \"batch: $name finished (exit status $status)\"; exit $status",
          "sh", (logs / "{1}.log").string(), "{1}", fs::read_symlink("/proc/self/exe").string()};
      if (!device.empty()) command.insert(command.end(), {"--device", device});
      command.insert(command.end(), {"process", "{2}", "--out", (out / "{1}").string(), "--backend", args->backend});
      if (args->procedural) command.push_back("--procedural");
      if (!args->template_dir.empty()) command.insert(command.end(), {"--template", fs::absolute(args->template_dir).string()});
      if (args->resume) command.push_back("--resume");
      command.insert(command.end(), {"--stereo", args->stereo, "--bend-solver", args->bend_solver});
      if (args->no_final_alignment) command.push_back("--no-final-alignment");
      command.insert(command.end(), {"::::", list_path.string()});
      // The jobs share the cores: each process's loops (geometry/parallel.h) get its part of them.
      const std::size_t share = worker_threads() / static_cast<std::size_t>(args->jobs);
      const std::string threads = std::to_string(std::max<std::size_t>(1, share));
      ::setenv("STICKBEND_THREADS", threads.c_str(), 0);
      const ProgramRun parallel = run_program(command);
      if (!parallel.error.empty()) throw std::runtime_error(parallel.error + parallel_hint);
      runs = read_job_log(job_log);
    }

    std::vector<ShotSummary> shots;
    for (const Job& job : jobs) {
      shots.push_back(summarize_result(out / job.name));
      // A run that stopped before its report: named by the shot, not by NNNN-, and sent to its log.
      if (fs::exists(out / job.name / "report.json")) continue;
      shots.back().shot = job.shot.filename().string();
      shots.back().problem =
          "no result: process stopped before its first frame (see " + (logs / (job.name + ".log")).string() + ")";
    }
    std::printf("\n");
    report_summary(shots, out, args->group_by);
    std::vector<std::string> failures;
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      const Job& job = jobs[i];
      const std::string log = (logs / (job.name + ".log")).string();
      if (job.done) {
        if (shots[i].status != ResultStatus::complete)
          failures.push_back(job.name + ": " + to_string(shots[i].status) + " in an earlier run: " + shots[i].problem);
      } else {
        const auto seq = std::find(to_run.begin(), to_run.end(), &job) - to_run.begin() + 1;
        const auto run = runs.find(static_cast<int>(seq));
        if (run == runs.end()) failures.push_back(job.name + ": did not finish (see " + log + ")");
        else if (!run->second.succeeded())
          failures.push_back(job.name + ": process ended with " + run->second.describe() + " (see " + log + ")");
      }
    }
    if (!failures.empty()) {
      std::fprintf(stderr, "stickbend: %zu of %zu shots failed:\n", failures.size(), jobs.size());
      for (const std::string& f : failures) std::fprintf(stderr, "  %s\n", f.c_str());
      throw CLI::RuntimeError(3);
    }
  });
}

}  // namespace sb::app
