// egotrack eval: score tracks or detections against MOTChallenge ground truth, and estimated
// ego-motion against true warps. Definitions: docs/evaluation.md.
#include <algorithm>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "cli_common.hpp"
#include "egotrack/config.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/evaluation/metrics.hpp"
#include "egotrack/evaluation/particle_precision.hpp"
#include "egotrack/evaluation/scores_json.hpp"
#include "egotrack/io/dataset_layout.hpp"
#include "egotrack/io/ego_csv.hpp"
#include "egotrack/io/mot.hpp"
#include "egotrack/io/object_masks.hpp"
#include "egotrack/io/particles_csv.hpp"

namespace egotrack {
namespace {

using cli::json;
namespace fs = std::filesystem;

struct EvalArgs {
  std::string gt, tracks, boxes, gt_ego, ego, frames = "gt", size, classes = "1";
  std::string masks, particles;  // particle precision
  double iou = 0.5, omega_b = 0.5, omega_g = 0.5;
  // eval.* from --config / --set; the flags above override them when given.
  cli::ConfigOptions config;
  bool has_iou = false, has_omega_b = false, has_omega_g = false, has_classes = false;
  int grid_step = 8;
  bool json = false;
  bool per_frame = false;
};

int parse_int(const std::string& text, const char* key) {
  int v = 0;
  const auto* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc{} || p != end) throw ConfigError(fmt::format("{} ('{}') must be an integer", key, text));
  return v;
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, sep)) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// --frames: "gt" (frames of the ground truth), "all" (of gt or results), or a list such as
// "1-20,40,60-80".
// A range's end is clipped to `last_frame`, the last frame of the ground truth or the results
// ("1-1999999999" means "to the end", not two billion frames to hold).
void parse_frames(const std::string& text, EvaluationOptions& o, int last_frame) {
  if (text == "gt") {
    o.frames = FrameSelection::GroundTruth;
    return;
  }
  if (text == "all") {
    o.frames = FrameSelection::Union;
    return;
  }
  o.frames = FrameSelection::List;
  for (const auto& item : split(text, ',')) {
    const auto dash = item.find('-', 1);
    const int a = parse_int(item.substr(0, dash), "--frames");
    const int b = dash == std::string::npos ? a : parse_int(item.substr(dash + 1), "--frames");
    if (b < a) throw ConfigError(fmt::format("--frames ('{}') has a range that ends before it starts", item));
    for (int f = a; f <= std::min(b, last_frame); ++f) o.frame_list.push_back(f);
  }
  if (o.frame_list.empty()) {
    throw ConfigError(fmt::format("--frames ('{}') must be gt, all or a list like 1-20,40 of frames up to {}", text,
                                  last_frame));
  }
}

void print_boxes(const EvaluationReport& r, const EvaluationOptions& o, const std::string& gt_path,
                 const std::string& res_path, bool untracked) {
  fmt::print("ground truth {}  results {}\n", gt_path, res_path);
  fmt::print("{} frames scored; ignore regions: {} gt rows, {} results on them; {} results in unscored frames\n\n",
             r.frames, r.ignored_gt, r.ignored_results, r.results_outside);
  const auto& d = r.detection;
  fmt::print("detection (IoU >= {:.2f})     gt    det     tp     fp     fn  precision  recall      F1  mean IoU\n", o.iou);
  fmt::print("                         {:6d} {:6d} {:6d} {:6d} {:6d}  {:9.4f} {:7.4f} {:7.4f}  {:8.4f}\n\n", d.gt,
             d.detections, d.tp, d.fp, d.fn, d.precision, d.recall, d.f1, d.mean_iou);
  const auto& s = r.objects;
  fmt::print("objects (Thoduka et al., omega_b {:.2f}, omega_g {:.2f})\n", o.omega_b, o.omega_g);
  fmt::print("                           n_gt    n_d   n_tp   n_fn   n_fp  partial     TPR     FNR     FDR\n");
  fmt::print("                         {:6d} {:6d} {:6d} {:6d} {:6d}  {:7d} {:7.4f} {:7.4f} {:7.4f}\n\n", s.n_gt,
             s.n_detections, s.n_tp, s.n_fn, s.n_fp, s.n_partial, s.tpr, s.fnr, s.fdr);
  const auto& m = r.mot;
  if (!m.computed) {
    fmt::print("CLEAR MOT / IDF1: skipped ({})\n",
               untracked ? "--boxes: detections without ids" : "some results have id -1: not tracks");
    return;
  }
  fmt::print("CLEAR MOT (IoU >= {:.2f})     MOTA    MOTP    IDF1     IDP     IDR   IDSW   Frag     MT     PT     ML\n",
             o.iou);
  fmt::print("                         {:7.4f} {:7.4f} {:7.4f} {:7.4f} {:7.4f} {:6d} {:6d} {:6d} {:6d} {:6d}\n", m.mota,
             m.motp, m.idf1, m.idp, m.idr, m.id_switches, m.fragmentations, m.mostly_tracked, m.partially_tracked,
             m.mostly_lost);
  fmt::print("                         {} gt ids, {} track ids; matches {}, fp {}, fn {}; IDTP {}, IDFP {}, IDFN {}\n",
             m.gt_ids, m.track_ids, m.matches, m.fp, m.fn, m.idtp, m.idfp, m.idfn);
}

void print_frames(const EvaluationReport& r) {
  fmt::print("\n  frame     gt    det     tp     fp     fn   IDSW\n");
  for (const auto& f : r.per_frame) {
    fmt::print("  {:5d} {:6d} {:6d} {:6d} {:6d} {:6d} {:6d}\n", f.frame, f.gt, f.detections, f.tp, f.fp, f.fn,
               f.id_switches);
  }
}

void print_registration(const RegistrationScores& r, const std::string& gt_path, const std::string& est_path,
                        cv::Size size, int step) {
  fmt::print("registration: true {}  estimated {}  ({}x{}, grid every {} px)\n", gt_path, est_path, size.width,
             size.height, step);
  fmt::print("  frame  ok   mean px  median px    max px\n");
  for (const auto& f : r.per_frame) {
    fmt::print("  {:5d}  {:>2}  {:8.4f}  {:9.4f}  {:8.4f}\n", f.frame, f.ok ? "y" : "n", f.mean, f.median, f.max);
  }
  fmt::print("overall: {} frames ({} not ok, {} without estimate): mean {:.4f}  median {:.4f}  max {:.4f} px\n",
             r.frames, r.not_ok, r.missing, r.mean, r.median, r.max);
}

std::vector<WarpSample> load_warps(const fs::path& path) {
  std::vector<WarpSample> out;
  for (const auto& row : read_ego_csv(path)) out.push_back({row.frame, row.warp, row.ok});
  return out;
}

// --gt: a MOTChallenge file, or a sequence folder whose layout defines its ground truth (MOT's
// gt/gt.txt, KITTI's label_02, DAVIS's masks; dataset_layout.hpp).
std::vector<BoxRecord> read_gt(const std::string& gt) {
  if (!fs::is_directory(gt)) return read_mot(gt);
  const DatasetInput input = resolve_dataset(gt);
  if (input.root) throw InputError(fmt::format("{}: a dataset root; --gt takes one sequence (or its gt file)", gt));
  const DatasetSequence& s = input.sequences.front();
  if (s.gt.empty()) throw InputError(fmt::format("{}: no ground truth in its layout ({})", gt, to_string(s.layout)));
  return read_sequence_ground_truth(s);
}

void print_particle_precision(const ParticlePrecisionReport& r, const std::string& masks, const std::string& particles,
                              bool per_frame) {
  fmt::print("particle precision: masks {}  particles {}\n", masks, particles);
  if (per_frame) {
    fmt::print("  frame  particles    weight  on objects  precision\n");
    for (const auto& f : r.per_frame) {
      fmt::print("  {:5d}  {:9d}  {:8.4f}  {:10.4f}  {:9.4f}\n", f.frame, f.particles, f.weight, f.on_objects,
                 f.precision);
    }
  }
  fmt::print("overall: {} frames scored, weight on moving objects {:.4f}\n", r.per_frame.size(), r.precision);
}

/// --masks with --particles: the share of particle weight on the masks' objects.
json particle_precision_mode(const EvalArgs& a, bool after_other_output) {
  const auto masks = list_object_masks(a.masks);
  const auto log = read_particles_csv(a.particles);
  const auto report = particle_precision(log, masks);
  // Sparse masks (FBMS labels every 20th frame) are expected: the skipped frames are named, the rest scored.
  if (!report.without_mask.empty()) {
    spdlog::warn("{}: {} frames with particles have no mask, skipped: {}", a.masks, report.without_mask.size(),
                 frame_ranges(report.without_mask));
  }
  if (!report.without_particles.empty()) {
    spdlog::debug("{}: {} masks of frames without particles (the first frame has none): {}", a.particles,
                 report.without_particles.size(), frame_ranges(report.without_particles));
  }
  if (report.per_frame.empty()) {
    throw InputError(fmt::format("{}: no frame of {} has a mask: nothing to score", a.masks, a.particles));
  }
  if (a.json) {
    json j = json::parse(particle_precision_json(report, a.per_frame));
    j["masks"] = a.masks;
    j["particles_file"] = a.particles;
    return j;
  }
  if (after_other_output) fmt::print("\n");
  print_particle_precision(report, a.masks, a.particles, a.per_frame);
  return {};
}

void run(const EvalArgs& a) {
  const bool boxes_mode = !a.gt.empty() || !a.tracks.empty() || !a.boxes.empty();
  const bool ego_mode = !a.gt_ego.empty() || !a.ego.empty();
  const bool particle_mode = !a.masks.empty() || !a.particles.empty();
  if (!boxes_mode && !ego_mode && !particle_mode) {
    throw ConfigError(
        "eval: give --gt with --tracks (or --boxes), and/or --gt-ego with --ego, and/or --masks with --particles");
  }
  // Checked before any scoring, so that a bad pair prints nothing else.
  if (particle_mode && a.masks.empty()) {
    throw ConfigError("--particles needs --masks DIR (the object masks to score them against)");
  }
  if (particle_mode && a.particles.empty()) {
    throw ConfigError("--masks needs --particles FILE (written by egotrack track --particles-out)");
  }
  json out = json::object();
  if (boxes_mode) {
    if (a.gt.empty()) throw ConfigError("--gt is required with --tracks / --boxes");
    if (a.tracks.empty() == a.boxes.empty()) throw ConfigError("--gt needs exactly one of --tracks and --boxes");
    EvaluationOptions o;
    static_cast<EvaluationConfig&>(o) = a.config.load().eval;
    if (a.has_iou) o.iou = a.iou;
    if (a.has_omega_b) o.omega_b = a.omega_b;
    if (a.has_omega_g) o.omega_g = a.omega_g;
    if (a.has_classes) {
      o.classes.clear();
      for (const auto& c : split(a.classes, ',')) o.classes.push_back(parse_int(c, "--classes"));
    }
    validate(static_cast<const EvaluationConfig&>(o));
    const bool untracked = !a.boxes.empty();
    const std::string& res_path = untracked ? a.boxes : a.tracks;
    const auto gt = read_gt(a.gt);
    auto results = read_mot(res_path);
    if (gt.empty()) spdlog::warn("{}: no ground-truth rows: every score is vacuous (MOTA 1 from nothing)", a.gt);
    int last_frame = 0;
    for (const auto& r : gt) last_frame = std::max(last_frame, r.frame);
    for (const auto& r : results) last_frame = std::max(last_frame, r.frame);
    parse_frames(a.frames, o, last_frame);
    if (untracked) {
      for (auto& r : results) r.id = -1;  // detections: identities are not scored
    }
    const auto report = [&] {
      try {
        return evaluate(gt, results, o);
      } catch (const InputError& e) {
        // evaluate() says "results: ..." or "ground truth: ...": name the file instead.
        const std::string m = e.what();
        const bool res = m.rfind("results", 0) == 0;
        throw InputError(fmt::format("{}{}", res ? res_path : a.gt, m.substr(m.find(':'))));
      }
    }();
    if (a.json) {
      out = nlohmann::json::parse(evaluation_json(report, o, a.per_frame, untracked));
      out["gt_file"] = a.gt;
      out["results_file"] = res_path;
      out["options"]["frames"] = a.frames;
    } else {
      print_boxes(report, o, a.gt, res_path, untracked);
      if (a.per_frame) print_frames(report);
    }
  }
  if (ego_mode) {
    if (a.gt_ego.empty() || a.ego.empty()) throw ConfigError("--gt-ego and --ego go together");
    if (a.size.empty()) throw ConfigError("--size WIDTHxHEIGHT is required with --ego (the grid covers the frame)");
    const cv::Size size = cli::parse_size(a.size, "--size");
    const auto truth = load_warps(a.gt_ego);
    const auto est = load_warps(a.ego);
    const auto reg = registration_error(truth, est, size, a.grid_step);
    if (a.json) {
      out["registration"] = nlohmann::json::parse(registration_json(reg));
      out["registration"]["size"] = {size.width, size.height};
      out["registration"]["grid_step"] = a.grid_step;
    } else {
      if (boxes_mode) fmt::print("\n");
      print_registration(reg, a.gt_ego, a.ego, size, a.grid_step);
    }
  }
  if (particle_mode) {
    json p = particle_precision_mode(a, boxes_mode || ego_mode);
    if (a.json) out["particle_precision"] = std::move(p);
  }
  if (a.json) fmt::print("{}\n", out.dump());
}

void setup(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  auto* cmd = app.add_subcommand("eval", "Score tracks/detections against ground truth, or ego-motion against true warps");
  cmd->add_option("--gt", args->gt, "Ground truth: MOTChallenge text (frame,id,left,top,width,height,conf,class,...), or a sequence folder "
                 "whose layout has it (MOT gt/gt.txt, KITTI label_02, DAVIS Annotations)");
  cmd->add_option("--tracks", args->tracks, "Tracks, MOTChallenge text (frame,id,left,top,width,height,conf,-1,-1,-1)");
  cmd->add_option("--boxes", args->boxes, "Detections without ids (like --tracks; MOT metrics are skipped)");
  cmd->add_option("--iou", args->iou, "IoU a match needs (detection scores, CLEAR MOT, IDF1)")->capture_default_str();
  cmd->add_option("--omega-b", args->omega_b, "Thoduka et al. TP: overlap > omega_b of the detections' area")
      ->capture_default_str();
  cmd->add_option("--omega-g", args->omega_g, "Thoduka et al. TP: overlap > omega_g of the GT box area")
      ->capture_default_str();
  cmd->add_option("--classes", args->classes, "Ground-truth classes to score, comma-separated (others are ignored)")
      ->capture_default_str();
  cmd->add_option("--frames", args->frames, "Frames to score: gt (those in the ground truth), all, or a list 1-20,40")
      ->capture_default_str();
  cmd->add_option("--gt-ego", args->gt_ego, "True ego-motion, ego CSV");
  cmd->add_option("--ego", args->ego, "Estimated ego-motion, ego CSV");
  cmd->add_option("--size", args->size, "Frame size WIDTHxHEIGHT for the registration grid");
  cmd->add_option("--masks", args->masks,
                  "Object masks for particle precision: DAVIS Annotations (00000.png), FBMS GroundTruth "
                  "(*_gt.pgm), egotrack synth masks/ (frame_000001.png)");
  cmd->add_option("--particles", args->particles, "Particles written by egotrack track --particles-out");
  cmd->add_option("--grid-step", args->grid_step, "Registration grid spacing, pixels")->capture_default_str();
  cmd->add_flag("--per-frame", args->per_frame, "Also list the counts (and particle precision) of every scored frame");
  cmd->add_flag("--json", args->json, "Print one JSON object with every number instead of tables");
  cli::add_config_options(*cmd, args->config, "eval.iou=0.3");
  cmd->callback([args, cmd] {
    args->has_iou = cmd->count("--iou") > 0;
    args->has_omega_b = cmd->count("--omega-b") > 0;
    args->has_omega_g = cmd->count("--omega-g") > 0;
    args->has_classes = cmd->count("--classes") > 0;
    // Warnings go to stderr (the progress sink), so that --json's stdout stays one object.
    cli::with_logging([&] { run(*args); });
  });
}

const bool registered = egotrack::cli::register_command(30, setup);

}  // namespace
}  // namespace egotrack
