// egotrack report: run the five compared pipelines over sequences with ground truth and write
// report.md (table + plots), the plots as PNG, and each method's tracks / ego-motion.
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli.hpp"
#include "cli_common.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/evaluation/report.hpp"
#include "progress.hpp"
#include "run_control.hpp"

namespace egotrack::cli {
namespace {

struct ReportArgs {
  std::vector<std::string> inputs;
  std::string out_dir = "report";
  std::string methods;
  bool skip_missing = false;
  SequenceOptions sequence;
  TrackerOverrides overrides;
  double iou = 0.5;
  int grid_step = 8;
  std::string command;  // the command line, quoted on the page
};

void run_report(const ReportArgs& a) {
  StopRequest::install();
  ReportOptions options;
  options.tracker = a.overrides.apply();
  options.frames = a.sequence.frame_options(options.tracker);
  options.evaluation.iou = a.iou;
  options.grid_step = a.grid_step;
  const auto methods = a.methods.empty() ? all_report_methods() : parse_report_methods(a.methods);

  // Locate every sequence first, so a missing gt.txt fails before any work is done.
  std::vector<ReportSequence> sequences;
  std::vector<std::string> skipped;
  std::map<std::string, int> names;
  for (const auto& input : a.inputs) {
    auto s = locate_sequence(input);
    if (!s) {
      if (!a.skip_missing) {
        throw InputError(fmt::format("{}: no ground truth (gt.txt beside the frames, or gt/gt.txt); "
                                     "--skip-missing leaves such folders out",
                                     input));
      }
      spdlog::warn("{}: no gt.txt, skipped", input);
      skipped.push_back(fmt::format("`{}`: no gt.txt", input));
      continue;
    }
    // Two inputs with the same folder name get distinct names (plots and outputs by name).
    if (const int n = names[s->name]++; n > 0) s->name += fmt::format("-{}", n + 1);
    sequences.push_back(*s);
  }
  if (sequences.empty()) throw InputError("report: no sequence with ground truth to compare");

  const fs::path out(a.out_dir);
  std::vector<SequenceReport> reports;
  for (const auto& s : sequences) {
    SequenceReport rep;
    rep.sequence = s;
    for (const auto m : methods) {
      std::optional<Progress> progress;  // made on the first frame, when the total is known
      MethodResult r = run_method(s, m, options, [&](int done, int total) {
        if (!progress) progress.emplace(fmt::format("{} {}", s.name, to_string(m)), total, !global_options().quiet);
        progress->update(done);
      });
      if (progress) progress->finish();
      write_method_outputs(r, out / s.name / std::string(to_string(m)));
      spdlog::info("{} {}: {} frames, {:.1f} frames/s, precision {:.3f} recall {:.3f}{}", s.name, to_string(m),
                   r.frames.size(), r.fps, r.scores.detection.precision, r.scores.detection.recall,
                   r.registration ? fmt::format(", registration {:.3f} px", r.registration->mean) : "");
      rep.methods.push_back(std::move(r));
      if (StopRequest::requested()) break;
    }
    if (rep.frame_size.empty()) {
      FrameSequence probe(s.frames, options.frames);
      if (auto f = probe.next()) rep.frame_size = f->size();
    }
    reports.push_back(std::move(rep));
    if (StopRequest::requested()) {
      spdlog::warn("interrupted; writing the report of what is done");
      break;
    }
  }
  write_report(reports, out, a.command, skipped);
  fmt::print("{} sequences x {} methods -> {}\n", reports.size(), methods.size(), (out / "report.md").string());
}

void setup(CLI::App& app) {
  auto a = std::make_shared<ReportArgs>();
  auto* cmd = app.add_subcommand("report", "Compare the ego-motion / detection methods on sequences with ground truth");
  cmd->add_option("SEQ", a->inputs, "Folders of frames with gt.txt beside them (optionally ego_gt.csv)")->required();
  cmd->add_option("-o,--output", a->out_dir, "Output folder: report.md, plots, <seq>/<method>/ outputs")
      ->capture_default_str();
  std::string defaults;
  for (const ReportMethod& m : all_report_methods()) defaults += (defaults.empty() ? "" : ",") + to_string(m);
  cmd->add_option("--methods", a->methods,
                  fmt::format("Comma-separated methods: an estimator ({}) with the particle filter, or NAME-threshold "
                              "with the threshold detector (default {})",
                              enum_choices<EstimatorKind>(), defaults));
  cmd->add_flag("--skip-missing", a->skip_missing, "Leave out folders without gt.txt (listed on the page) instead of failing");
  cmd->add_option("--iou", a->iou, "IoU a match needs")->capture_default_str();
  cmd->add_option("--grid-step", a->grid_step, "Registration error grid spacing, pixels")->capture_default_str();
  add_sequence_options(*cmd, a->sequence);
  add_config_options(*cmd, a->overrides);
  cmd->add_option("--model", a->overrides.model, "Warp model of the feature methods (default affine)");
  cmd->add_option("--seed", a->overrides.seed, "Random seed of the particle filter (default 1)");
  cmd->add_option("--threads", a->overrides.threads, "Worker threads (0 = all cores)");
  cmd->callback([a, cmd] {
    setup_logging(global_options().verbosity, global_options().quiet);
    std::string line = "egotrack report";
    for (const auto& i : a->inputs) line += " " + i;
    line += " -o " + a->out_dir;
    if (!a->methods.empty()) line += " --methods " + a->methods;
    if (a->sequence.stride != 1) line += fmt::format(" --stride {}", a->sequence.stride);
    for (const char* flag : {"--first", "--last", "--resize", "--config", "--set", "--model", "--seed", "--iou",
                             "--grid-step"}) {
      if (cmd->count(flag) == 0) continue;
      for (const auto& value : cmd->get_option(flag)->results()) line += fmt::format(" {} {}", flag, value);
    }
    if (a->skip_missing) line += " --skip-missing";
    a->command = line;
    run_report(*a);
  });
}

const bool registered = register_command(40, setup);

}  // namespace
}  // namespace egotrack::cli
