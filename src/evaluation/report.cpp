#include "egotrack/evaluation/report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/core/timing.hpp"
#include "egotrack/detector.hpp"
#include "egotrack/tracker.hpp"
#include "egotrack/core/warp.hpp"
#include "egotrack/io/atomic_file.hpp"
#include "egotrack/evaluation/plot.hpp"
#include "egotrack/io/mot.hpp"

namespace egotrack {

namespace fs = std::filesystem;

// --- Methods ------------------------------------------------------------------------------

namespace {

constexpr std::string_view kThresholdSuffix = "-threshold";
constexpr std::string_view kFourierMellinThreshold = "fm-threshold";  // Thoduka et al.'s own name

// Human names of the estimators that differ from their command-line names.
std::string estimator_label(EstimatorKind kind) {
  switch (kind) {
    case EstimatorKind::FourierMellin: return "Fourier-Mellin";
    case EstimatorKind::Ransac: return "RANSAC";
    default: return std::string(to_string(kind));
  }
}

std::string valid_method_names() {
  return fmt::format("{}, each with {}, or {}", enum_choices<EstimatorKind>(", "), kThresholdSuffix,
                     kFourierMellinThreshold);
}

}  // namespace

std::string to_string(const ReportMethod& method) {
  if (!method.threshold) return std::string(to_string(method.estimator));
  if (method.estimator == EstimatorKind::FourierMellin) return std::string(kFourierMellinThreshold);
  return std::string(to_string(method.estimator)) + std::string(kThresholdSuffix);
}

std::string label(const ReportMethod& method) {
  return estimator_label(method.estimator) + (method.threshold ? " + threshold" : " + PF");
}

ReportMethod parse_report_method(std::string_view name) {
  if (name == kFourierMellinThreshold) return ReportMethod::FourierMellinThreshold;
  ReportMethod m;
  if (name.size() > kThresholdSuffix.size() && name.substr(name.size() - kThresholdSuffix.size()) == kThresholdSuffix) {
    m.threshold = true;
    name.remove_suffix(kThresholdSuffix.size());
  }
  const auto kind = enum_from_string<EstimatorKind>(name);
  if (!kind) {
    throw ConfigError(fmt::format("--methods: unknown method '{}{}' (valid: {})", name,
                                  m.threshold ? kThresholdSuffix : "", valid_method_names()));
  }
  m.estimator = *kind;
  return m;
}

std::vector<ReportMethod> parse_report_methods(std::string_view list) {
  std::vector<ReportMethod> out;
  std::size_t pos = 0;
  while (pos <= list.size()) {
    const auto comma = std::min(list.find(',', pos), list.size());
    auto item = list.substr(pos, comma - pos);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    if (!item.empty()) {
      const auto m = parse_report_method(item);
      if (std::find(out.begin(), out.end(), m) == out.end()) out.push_back(m);
    }
    pos = comma + 1;
  }
  if (out.empty()) throw ConfigError(fmt::format("--methods ('{}') names no method", list));
  return out;
}

std::vector<ReportMethod> all_report_methods() {
  return {ReportMethod::TwoPassFilter, ReportMethod::ThreeBestFilter, ReportMethod::FourierMellinFilter,
          ReportMethod::FourierMellinThreshold, ReportMethod::RansacFilter};
}

bool uses_particle_filter(const ReportMethod& method) { return !method.threshold; }

cv::Scalar method_color(const ReportMethod& method) {
  // Tableau-like palette, BGR: one colour per estimator, red for every threshold pipeline.
  if (method.threshold) return {40, 39, 214};
  static const std::array<cv::Scalar, 8> palette{{{180, 119, 31},     // blue: two-pass
                                                        {14, 127, 255},     // orange: three-best
                                                        {189, 103, 148},    // purple: RANSAC
                                                        {44, 160, 44},      // green: Fourier-Mellin
                                                        {75, 86, 140},      // brown
                                                        {194, 119, 227},    // pink
                                                        {127, 127, 127},    // grey
                                                        {34, 189, 188}}};   // olive
  return palette[static_cast<std::size_t>(method.estimator) % palette.size()];
}

// --- Sequences ----------------------------------------------------------------------------

std::optional<ReportSequence> locate_sequence(const fs::path& folder) {
  if (!fs::is_directory(folder)) throw InputError(fmt::format("{}: no such folder", folder.string()));
  const DatasetInput input = resolve_dataset(folder);
  if (input.root)
    throw InputError(fmt::format("{}: a dataset root of {} sequences; give the sequence folders", folder.string(),
                                 input.sequences.size()));
  const DatasetSequence& d = input.sequences.front();
  if (d.gt.empty()) return std::nullopt;
  ReportSequence s;
  s.name = d.name;
  s.frames = d.frames;
  s.gt = d.gt;
  s.gt_format = d.gt_format;
  fs::path base = folder;
  if (base.filename().empty()) base = base.parent_path();
  for (const fs::path& candidate : {s.gt.parent_path() / "ego_gt.csv", s.frames / "ego_gt.csv", base / "ego_gt.csv"}) {
    if (fs::is_regular_file(candidate)) {
      s.ego_gt = candidate;
      break;
    }
  }
  return s;
}

std::vector<WarpSample> truth_over_frames(const std::vector<WarpSample>& truth, const std::vector<int>& frames) {
  std::map<int, const WarpSample*> by_frame;
  for (const auto& t : truth) by_frame[t.frame] = &t;
  std::vector<WarpSample> out;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const int a = frames[i - 1], b = frames[i];
    if (b == a + 1) {
      if (auto it = by_frame.find(b); it != by_frame.end()) out.push_back({b, it->second->warp, true});
      continue;
    }
    cv::Matx33d H_b_a = cv::Matx33d::eye();
    bool complete = true;
    for (int f = a + 1; f <= b && complete; ++f) {
      auto it = by_frame.find(f);
      if (it == by_frame.end()) {
        complete = false;
      } else {
        H_b_a = it->second->warp.H_cur_prev * H_b_a;
      }
    }
    if (!complete || std::abs(H_b_a(2, 2)) < 1e-12) continue;
    std::array<double, 8> h{};
    for (int k = 0; k < 8; ++k) h[k] = H_b_a(k / 3, k % 3) / H_b_a(2, 2);
    out.push_back({b, make_warp(WarpModelKind::Homography, h, {}), true});
  }
  return out;
}

// --- Running one method -------------------------------------------------------------------

MethodResult run_method(const ReportSequence& sequence, ReportMethod method, const ReportOptions& options,
                        const ReportProgress& progress) {
  validate(options.evaluation);
  if (options.grid_step < 1) throw ConfigError(fmt::format("--grid-step ({}) must be at least 1", options.grid_step));
  DatasetSequence gt_source;
  gt_source.gt = sequence.gt;
  gt_source.gt_format = sequence.gt_format;
  const auto gt = read_sequence_ground_truth(gt_source);
  std::vector<WarpSample> truth;
  if (!sequence.ego_gt.empty()) {
    for (const auto& row : read_ego_csv(sequence.ego_gt)) truth.push_back({row.frame, row.warp, true});
  }

  FrameSequence frames(sequence.frames, options.frames);
  const int total = frames.size();
  MethodResult r;
  r.method = method;

  // Exactly one of the two pipelines is built.
  TrackerConfig config = options.tracker;
  config.ego.kind = method.estimator;
  std::optional<Tracker> tracker;
  std::optional<Detector> detector;
  if (uses_particle_filter(method)) {
    tracker.emplace(config);
  } else {
    detector.emplace(config);
  }

  cv::Size size;
  while (auto frame = frames.next()) {
    if (size.empty()) size = frame->size();
    ReportFrame f;
    f.frame = frame->index;
    const auto t0 = Clock::now();
    if (tracker) {
      const TrackerResult& tr = tracker->process(*frame);
      f.ms = ms_since(t0);
      f.particles = static_cast<int>(tr.particles.size());
      if (!tr.first) {
        f.ego_ok = tr.ego.ok;
        r.ego.push_back(to_ego_csv_row(tr.frame, tr.ego));
      }
      for (const Track& t : tr.tracks) {
        if (t.state != TrackState::Confirmed) continue;
        r.boxes.push_back(BoxRecord{tr.frame, t.id, scale_box(t.box, frames.to_input_scale()), t.confidence, -1});
        ++f.boxes;
      }
      for (BoxRecord b : tr.backfill) {  // earlier frames' boxes of the tracks confirmed now
        b.box = scale_box(b.box, frames.to_input_scale());
        r.boxes.push_back(b);
      }
    } else {
      const DetectorResult& dr = detector->process(*frame);
      f.ms = ms_since(t0);
      if (!dr.first) {
        f.ego_ok = dr.ego.ok;
        r.ego.push_back(to_ego_csv_row(dr.frame, dr.ego));
      }
      for (BoxRecord b : dr.boxes) {
        b.box = scale_box(b.box, frames.to_input_scale());
        r.boxes.push_back(b);
      }
      f.boxes = static_cast<int>(dr.boxes.size());
    }
    if (r.frames.size() > 0 && !f.ego_ok) ++r.ego_failures;
    r.seconds += f.ms / 1000.0;
    r.frames.push_back(f);
    if (progress) progress(static_cast<int>(r.frames.size()), total);
  }
  if (r.frames.size() < 2) {
    throw InputError(fmt::format("{}: needs at least two frames, found {}", sequence.frames.string(), r.frames.size()));
  }
  r.fps = r.seconds > 0 ? static_cast<double>(r.frames.size()) / r.seconds : 0.0;

  std::vector<int> processed;
  for (const auto& f : r.frames) processed.push_back(f.frame);

  if (!truth.empty()) {
    const auto truth_s = truth_over_frames(truth, processed);
    // The truth is in the input's pixels: under --resize, so are the estimates scored.
    const cv::Point2d to_input = frames.to_input_scale();
    const bool resized = to_input != cv::Point2d(1.0, 1.0);
    const cv::Size input = resized ? frames.input_size() : size;
    std::vector<WarpSample> est;
    for (const auto& row : r.ego) {
      est.push_back({row.frame, resized ? rescale_warp(row.warp, to_input, input) : row.warp, row.ok});
    }
    r.registration = registration_error(truth_s, est, input, options.grid_step);
    std::map<int, double> err;
    for (const auto& e : r.registration->per_frame) err[e.frame] = e.mean;
    for (auto& f : r.frames) {
      if (auto it = err.find(f.frame); it != err.end()) f.registration = it->second;
    }
  }

  // Score only the ground-truth frames that were processed (a stride skips the others).
  std::set<int> gt_frames;
  for (const auto& g : gt) gt_frames.insert(g.frame);
  for (int f : processed) {
    if (gt_frames.count(f)) r.scored_frames.push_back(f);
  }
  EvaluationOptions eo;
  static_cast<EvaluationConfig&>(eo) = options.evaluation;
  eo.frames = FrameSelection::List;
  eo.frame_list = r.scored_frames;
  r.scores = evaluate(gt, r.boxes, eo);
  return r;
}

void write_method_outputs(const MethodResult& result, const fs::path& dir) {
  fs::create_directories(dir);
  write_mot(dir / (uses_particle_filter(result.method) ? "tracks.txt" : "boxes.txt"), result.boxes);
  EgoCsvWriter ego(dir / "ego.csv");
  for (const auto& row : result.ego) ego.write(row);
  ego.close();
}

// --- The page -----------------------------------------------------------------------------

namespace {

std::string num(double v, int decimals) { return fmt::format("{:.{}f}", v, decimals); }

std::string safe_name(const std::string& name) {
  std::string out;
  for (char c : name) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return out.empty() ? "sequence" : out;
}

void write_png(const fs::path& path, const cv::Mat& img) {
  if (!cv::imwrite(path.string(), img, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
    throw InputError(fmt::format("{}: cannot write the plot", path.string()));
  }
}

}  // namespace

std::string table_row(const SequenceReport& sequence, const MethodResult& m) {
  const auto& d = m.scores.detection;
  const auto& o = m.scores.objects;
  const auto& mot = m.scores.mot;
  const std::string reg_mean = m.registration ? num(m.registration->mean, 3) : "–";
  const std::string reg_median = m.registration ? num(m.registration->median, 3) : "–";
  const std::string mota = mot.computed ? num(mot.mota, 3) : "–";
  const std::string idf1 = mot.computed ? num(mot.idf1, 3) : "–";
  return fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                     sequence.sequence.name, label(m.method), m.frames.size(), m.ego_failures, reg_mean, reg_median,
                     num(d.precision, 3), num(d.recall, 3), num(d.f1, 3), num(o.tpr, 3), num(o.fnr, 3), num(o.fdr, 3),
                     mota, idf1, num(m.fps, 1));
}

void write_report(const std::vector<SequenceReport>& sequences, const fs::path& outdir, const std::string& command,
                  const std::vector<std::string>& skipped) {
  fs::create_directories(outdir);
  std::string md;
  md += "# egotrack method comparison\n\n";
  md += fmt::format("Generated by\n\n    {}\n\n", command);
  md += "Registration error: mean over a grid (every 8 px) of |W_est(p) - W_true(p)| per frame, then mean / median "
        "over frames (\"–\": no ego_gt.csv). Detection scores at IoU >= 0.5 (precision, recall, F1); "
        "Thoduka et al.'s object scores TPR / FNR / FDR; MOTA and IDF1 only for the particle-filter methods "
        "(threshold detections carry no identities). Scored frames: the ground-truth frames that were processed. "
        "frames/s: wall time of the pipeline only (no decoding, no rendering, no file output). Definitions: "
        "docs/evaluation.md.\n\n";
  md += "| sequence | method | frames | ego not ok | reg. err. mean (px) | reg. err. median (px) | precision | recall | "
        "F1 | TPR | FNR | FDR | MOTA | IDF1 | frames/s |\n";
  md += "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& s : sequences) {
    for (const auto& m : s.methods) md += table_row(s, m) + "\n";
  }
  if (!skipped.empty()) {
    md += "\nSkipped inputs:\n\n";
    for (const auto& s : skipped) md += "- " + s + "\n";
  }

  for (const auto& s : sequences) {
    const std::string base = safe_name(s.sequence.name);
    md += fmt::format("\n## {}\n\n", s.sequence.name);
    md += fmt::format("Frames `{}` ({}x{}), ground truth `{}`{}.\n\n", s.sequence.frames.string(), s.frame_size.width,
                      s.frame_size.height, s.sequence.gt.string(),
                      s.sequence.ego_gt.empty() ? ", no true ego-motion"
                                                : fmt::format(", true ego-motion `{}`", s.sequence.ego_gt.string()));
    md += "| method | scored frames | gt boxes | boxes | TP | FP | FN | ID switches | mean IoU | mean particles | ms/frame |\n";
    md += "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const auto& m : s.methods) {
      const auto& d = m.scores.detection;
      double particles = 0;
      for (const auto& f : m.frames) particles += f.particles;
      particles /= std::max<std::size_t>(1, m.frames.size());
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", label(m.method),
                        m.scored_frames.size(), d.gt, d.detections, d.tp, d.fp, d.fn,
                        m.scores.mot.computed ? std::to_string(m.scores.mot.id_switches) : "–", num(d.mean_iou, 3),
                        uses_particle_filter(m.method) ? num(particles, 0) : "–",
                        num(m.frames.empty() ? 0.0 : 1000.0 * m.seconds / m.frames.size(), 1));
    }
    md += "\n";

    const bool has_truth = std::any_of(s.methods.begin(), s.methods.end(), [](const MethodResult& m) { return m.registration.has_value(); });
    if (has_truth) {
      // One line per estimator: both Fourier-Mellin methods run the same estimator on the
      // same frames, so their errors are identical and one line would hide the other.
      std::vector<PlotSeries> series;
      std::vector<EstimatorKind> drawn;
      for (const auto& m : s.methods) {
        if (!m.registration) continue;
        const EstimatorKind kind = m.method.estimator;
        if (std::find(drawn.begin(), drawn.end(), kind) != drawn.end()) continue;
        drawn.push_back(kind);
        PlotSeries ps{estimator_label(kind), method_color(m.method), {}};
        for (const auto& f : m.frames) {
          if (f.registration >= 0) ps.points.emplace_back(f.frame, f.registration);
        }
        series.push_back(std::move(ps));
      }
      const std::string file = base + "_registration.png";
      write_png(outdir / file, plot_lines(series, {fmt::format("{}: registration error per frame", s.sequence.name),
                                                   "frame", "mean grid error (px, log)", {600, 300}, true}));
      md += fmt::format("![registration error per frame]({})\n\n", file);
    }
    {
      std::vector<PlotSeries> series;
      for (const auto& m : s.methods) {
        if (!uses_particle_filter(m.method)) continue;
        PlotSeries ps{std::string(label(m.method)), method_color(m.method), {}};
        // The first frame has no particles yet (the filter starts on the first difference).
        for (std::size_t i = 1; i < m.frames.size(); ++i) ps.points.emplace_back(m.frames[i].frame, m.frames[i].particles);
        series.push_back(std::move(ps));
      }
      if (!series.empty()) {
        const std::string file = base + "_particles.png";
        write_png(outdir / file, plot_lines(series, {fmt::format("{}: particle count (KLD-sampling)", s.sequence.name),
                                                     "frame", "particles", {600, 300}, false}));
        md += fmt::format("![particle count per frame]({})\n\n", file);
      }
    }
    {
      std::vector<std::string> groups;
      std::vector<std::vector<double>> values;
      for (const auto& m : s.methods) {
        groups.emplace_back(label(m.method));
        values.push_back({m.scores.detection.precision, m.scores.detection.recall, m.scores.detection.f1});
      }
      const std::string file = base + "_precision_recall.png";
      write_png(outdir / file, plot_bars(groups, {"precision", "recall", "F1"},
                                         {{180, 119, 31}, {14, 127, 255}, {120, 120, 120}}, values,
                                         {fmt::format("{}: detection at IoU 0.5", s.sequence.name), "", "score",
                                          {600, 300}, false}));
      md += fmt::format("![precision and recall per method]({})\n", file);
    }
  }
  AtomicFile out(outdir / "report.md");
  out.stream() << md;
  out.commit();
}

}  // namespace egotrack
