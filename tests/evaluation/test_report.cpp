// The comparison report: the library parts (method names, ticks, stride-composed truth,
// plots) and `egotrack report` end to end on two generated sequences, its table checked
// against `egotrack eval` run on the outputs it wrote.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>

#include <sys/wait.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/io/ego_csv.hpp"
#include "egotrack/io/mot.hpp"
#include "egotrack/evaluation/plot.hpp"
#include "egotrack/evaluation/report.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/core/warp.hpp"
#include "test_support.hpp"

using namespace egotrack;
namespace fs = std::filesystem;

namespace {

using test::capture;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> split_row(const std::string& row) {
  std::vector<std::string> cells;
  std::stringstream ss(row);
  std::string cell;
  std::getline(ss, cell, '|');  // before the first bar
  while (std::getline(ss, cell, '|')) {
    const auto a = cell.find_first_not_of(' '), b = cell.find_last_not_of(' ');
    cells.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
  }
  if (!cells.empty() && cells.back().empty()) cells.pop_back();
  return cells;
}

/// The summary table's rows (15 cells each) keyed by "sequence|method label".
std::map<std::string, std::vector<std::string>> table_rows(const std::string& md) {
  std::map<std::string, std::vector<std::string>> rows;
  std::stringstream ss(md);
  std::string line;
  bool in_table = false;
  while (std::getline(ss, line)) {
    if (line.rfind("| sequence | method |", 0) == 0) {
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    if (line.rfind("|---", 0) == 0) continue;
    if (line.rfind("|", 0) != 0) break;
    const auto cells = split_row(line);
    if (cells.size() == 15) rows[cells[0] + "|" + cells[1]] = cells;
  }
  return rows;
}

fs::path make_sequence(const fs::path& dir, CameraMotion camera, unsigned seed) {
  SynthConfig c;
  c.frames = 20;
  c.size = {160, 120};
  c.seed = seed;
  c.objects = 2;
  c.camera = camera;
  write_synthetic(generate_synthetic(c), dir);
  return dir;
}

double cell(const std::vector<std::string>& row, int i) { return std::stod(row.at(i)); }

// Column indices of the summary table.
enum Col { Seq, Method, Frames, NotOk, RegMean, RegMedian, Precision, Recall, F1, Tpr, Fnr, Fdr, Mota, Idf1, Fps };

}  // namespace

TEST(ReportMethods, NamesRoundTripAndListsParse) {
  for (const auto m : all_report_methods()) EXPECT_EQ(parse_report_method(to_string(m)), m);
  EXPECT_EQ(all_report_methods().size(), 5u);
  const auto list = parse_report_methods("ransac, two-pass,,ransac");
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0], ReportMethod::RansacFilter);
  EXPECT_EQ(list[1], ReportMethod::TwoPassFilter);
  EXPECT_THROW((void)parse_report_methods(""), ConfigError);
  try {
    (void)parse_report_methods("two-pass,sift");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'sift'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(uses_particle_filter(ReportMethod::FourierMellinThreshold));
  EXPECT_TRUE(uses_particle_filter(ReportMethod::FourierMellinFilter));
}

TEST(ReportPlot, NiceTicksAreRoundAndCoverTheRange) {
  const auto t = nice_ticks(0.0, 4800.0, 6);
  ASSERT_GE(t.size(), 4u);
  EXPECT_DOUBLE_EQ(t.front(), 0.0);
  EXPECT_DOUBLE_EQ(t[1] - t[0], 1000.0);
  EXPECT_LE(t.back(), 4800.0);
  const auto s = nice_ticks(0.013, 0.092, 5);
  ASSERT_GE(s.size(), 3u);
  EXPECT_NEAR(s[1] - s[0], 0.02, 1e-12);
  EXPECT_NEAR(s.front(), 0.02, 1e-12);
  EXPECT_FALSE(nice_ticks(3.0, 3.0).empty());  // a flat range still gets ticks
}

TEST(ReportPlot, LinesAndBarsDrawTheirColours) {
  const cv::Scalar red{0, 0, 255}, green{0, 200, 0};
  std::vector<PlotSeries> series{{"a", red, {{1, 1}, {2, 3}, {3, 2}}}, {"b", green, {{1, 0.5}, {3, 4}}}};
  const cv::Mat img = plot_lines(series, {"title", "frame", "value", {400, 300}, false});
  ASSERT_EQ(img.size(), cv::Size(400, 300));
  ASSERT_EQ(img.type(), CV_8UC3);
  auto count = [&](const cv::Mat& m, const cv::Scalar& c) {
    cv::Mat mask;
    cv::inRange(m, c, c, mask);
    return cv::countNonZero(mask);
  };
  EXPECT_GT(count(img, red), 50);  // the line plus its legend swatch
  EXPECT_GT(count(img, green), 50);
  const cv::Mat log = plot_lines(series, {"t", "x", "y", {400, 300}, true});
  EXPECT_GT(count(log, red), 50);
  const cv::Mat bars = plot_bars({"m1", "m2 + PF"}, {"precision", "recall"}, {red, green}, {{0.5, 1.0}, {0.25, 0.0}},
                                 {"t", "", "score", {400, 300}, false});
  ASSERT_EQ(bars.size(), cv::Size(400, 300));
  // Bar areas scale with the values: 0.5 + 0.25 of red against 1.0 + 0 of green (plus swatches).
  const int r = count(bars, red), g = count(bars, green);
  EXPECT_GT(r, 0);
  EXPECT_GT(g, 0);
  EXPECT_NEAR(static_cast<double>(r) / g, 0.75, 0.15);
}

TEST(ReportTruth, StrideComposesTheTrueWarps) {
  SynthConfig c;
  c.frames = 7;
  c.size = {96, 72};
  c.camera = CameraMotion::Mixed;
  const auto seq = generate_synthetic(c);
  std::vector<WarpSample> truth;
  for (std::size_t i = 0; i < seq.ego_truth.size(); ++i) truth.push_back({static_cast<int>(i) + 2, seq.ego_truth[i], true});
  const auto s1 = truth_over_frames(truth, {1, 2, 3});
  ASSERT_EQ(s1.size(), 2u);
  EXPECT_EQ(s1[0].frame, 2);
  EXPECT_EQ(s1[0].warp.params, seq.ego_truth[0].params);
  const auto s3 = truth_over_frames(truth, {1, 4, 7});
  ASSERT_EQ(s3.size(), 2u);
  EXPECT_EQ(s3[1].frame, 7);
  // Frame 4 -> 7 is truth[4..6] chained: map a point step by step.
  const cv::Point2d p{30, 20};
  const cv::Point2d q = seq.ego_truth[5].map(seq.ego_truth[4].map(seq.ego_truth[3].map(p)));
  const cv::Point2d r = s3[1].warp.map(p);
  EXPECT_NEAR(r.x, q.x, 1e-6);
  EXPECT_NEAR(r.y, q.y, 1e-6);
  // A gap in the truth leaves that frame out.
  truth.erase(truth.begin() + 1);  // frame 3
  EXPECT_EQ(truth_over_frames(truth, {1, 4, 7}).size(), 1u);
}

TEST(ReportSequenceLookup, FindsGroundTruthOrSaysThereIsNone) {
  const auto dir = test::scratch("report/lookup");
  make_sequence(dir / "seq", CameraMotion::Pan, 3);
  const auto s = locate_sequence(dir / "seq");
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->name, "seq");
  EXPECT_EQ(s->gt, dir / "seq" / "gt.txt");
  EXPECT_EQ(s->ego_gt, dir / "seq" / "ego_gt.csv");
  // MOTChallenge layout: frames in img1/, ground truth in gt/gt.txt.
  fs::create_directories(dir / "mot" / "img1");
  fs::create_directories(dir / "mot" / "gt");
  fs::copy_file(dir / "seq" / "frame_000001.png", dir / "mot" / "img1" / "000001.png");
  fs::copy_file(dir / "seq" / "gt.txt", dir / "mot" / "gt" / "gt.txt");
  const auto m = locate_sequence(dir / "mot");
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->frames, dir / "mot" / "img1");
  EXPECT_TRUE(m->ego_gt.empty());
  fs::remove(dir / "seq" / "gt.txt");
  EXPECT_FALSE(locate_sequence(dir / "seq").has_value());
  EXPECT_THROW((void)locate_sequence(dir / "nothing"), InputError);
  fs::create_directories(dir / "empty");
  EXPECT_THROW((void)locate_sequence(dir / "empty"), InputError);
}

TEST(ReportCommand, TableRowsPlotsAndNumbersAgreeWithEval) {
  const auto dir = test::scratch("report/cli");
  const auto rot = make_sequence(dir / "rot", CameraMotion::Rotate, 11);
  const auto fwd = make_sequence(dir / "fwd", CameraMotion::Forward, 12);
  const auto out = dir / "out";
  const std::string cli = test::cli().string();
  const auto run = capture(cli + " -q report " + rot.string() + " " + fwd.string() + " -o " + out.string() +
                           " --threads 1");
  ASSERT_EQ(run.status, 0) << run.text;

  const std::string md = read_text(out / "report.md");
  const auto rows = table_rows(md);
  ASSERT_EQ(rows.size(), 10u) << md;  // 2 sequences x 5 methods
  for (const char* seq : {"rot", "fwd"}) {
    for (const auto m : all_report_methods()) {
      const auto key = std::string(seq) + "|" + std::string(label(m));
      ASSERT_TRUE(rows.count(key)) << key << "\n" << md;
      const auto& row = rows.at(key);
      EXPECT_EQ(row[Frames], "20") << key;
      EXPECT_GT(cell(row, Fps), 0.0) << key;
      EXPECT_NE(row[RegMean], "–") << key;  // the sequences have ego_gt.csv
      if (uses_particle_filter(m)) {
        EXPECT_NE(row[Mota], "–") << key;
      } else {
        EXPECT_EQ(row[Mota], "–") << key;  // detections carry no identities
      }
    }
    for (const char* plot : {"_registration.png", "_particles.png", "_precision_recall.png"}) {
      const auto file = out / (std::string(seq) + plot);
      const cv::Mat img = cv::imread(file.string());
      ASSERT_FALSE(img.empty()) << file;
      EXPECT_GE(img.cols, 320) << file;
      EXPECT_NE(md.find(std::string(seq) + plot), std::string::npos) << plot;  // embedded in the page
    }
  }

  // The table's numbers are what `egotrack eval` says about the outputs the report wrote.
  for (const auto& [seq, m] : std::vector<std::pair<fs::path, ReportMethod>>{
           {rot, ReportMethod::TwoPassFilter}, {fwd, ReportMethod::FourierMellinThreshold}}) {
    const std::string name = seq.filename().string();
    const auto& row = rows.at(name + "|" + std::string(label(m)));
    const auto method_dir = out / name / std::string(to_string(m));
    const bool tracked = uses_particle_filter(m);
    const auto boxes = capture(cli + " eval --gt " + (seq / "gt.txt").string() + (tracked ? " --tracks " : " --boxes ") +
                               (method_dir / (tracked ? "tracks.txt" : "boxes.txt")).string() + " --json");
    ASSERT_EQ(boxes.status, 0) << boxes.text;
    const auto j = nlohmann::json::parse(boxes.text);
    EXPECT_NEAR(cell(row, Precision), j["detection"]["precision"].get<double>(), 5e-4) << name;
    EXPECT_NEAR(cell(row, Recall), j["detection"]["recall"].get<double>(), 5e-4) << name;
    EXPECT_NEAR(cell(row, F1), j["detection"]["f1"].get<double>(), 5e-4) << name;
    EXPECT_NEAR(cell(row, Tpr), j["objects"]["tpr"].get<double>(), 5e-4) << name;
    EXPECT_NEAR(cell(row, Fnr), j["objects"]["fnr"].get<double>(), 5e-4) << name;
    EXPECT_NEAR(cell(row, Fdr), j["objects"]["fdr"].get<double>(), 5e-4) << name;
    if (tracked) {
      ASSERT_FALSE(j["mot"].is_null());
      EXPECT_NEAR(cell(row, Mota), j["mot"]["mota"].get<double>(), 5e-4) << name;
      EXPECT_NEAR(cell(row, Idf1), j["mot"]["idf1"].get<double>(), 5e-4) << name;
    }
    const auto ego = capture(cli + " eval --gt-ego " + (seq / "ego_gt.csv").string() + " --ego " +
                             (method_dir / "ego.csv").string() + " --size 160x120 --json");
    ASSERT_EQ(ego.status, 0) << ego.text;
    const auto e = nlohmann::json::parse(ego.text);
    EXPECT_NEAR(cell(row, RegMean), e["registration"]["mean"].get<double>(), 5e-4) << name;
    EXPECT_NEAR(cell(row, RegMedian), e["registration"]["median"].get<double>(), 5e-4) << name;
    EXPECT_EQ(std::stoi(row[NotOk]), e["registration"]["not_ok"].get<int>()) << name;
  }
}

TEST(ReportCommand, ResizedRunsScoreTheirWarpsInTheInputsPixels) {
  // ego_gt.csv is in the input's pixels; under --resize the estimated warps are carried there
  // (rescale_warp) before they are compared. Measured: 0.010 px native, 0.031 px at half size;
  // comparing the half-size warps as they are gave 0.41 px.
  const auto dir = test::scratch("report/resize");
  SynthConfig c;
  c.frames = 20;
  c.size = {320, 240};
  c.seed = 5;
  write_synthetic(generate_synthetic(c), dir / "seq");
  const std::string cli = test::cli().string();
  double reg[2] = {0, 0};
  for (int resized = 0; resized < 2; ++resized) {
    const auto out = dir / (resized ? "half" : "native");
    const auto run = capture(cli + " -q report " + (dir / "seq").string() + " --methods two-pass --threads 1 -o " +
                             out.string() + (resized ? " --resize 160x120" : ""));
    ASSERT_EQ(run.status, 0) << run.text;
    const auto rows = table_rows(read_text(out / "report.md"));
    ASSERT_EQ(rows.size(), 1u);
    reg[resized] = cell(rows.begin()->second, RegMean);
  }
  EXPECT_LT(reg[0], 0.05);
  EXPECT_LT(reg[1], 0.1) << "half-size warps scored in full-size pixels";
}

TEST(ReportCommand, MethodsStrideAndBadInputs) {
  const auto dir = test::scratch("report/options");
  const auto seq = make_sequence(dir / "pan", CameraMotion::Pan, 21);
  const std::string cli = test::cli().string();
  const auto out = dir / "out";
  const auto run = capture(cli + " -q report " + seq.string() + " -o " + out.string() +
                           " --methods ransac,fm-threshold --stride 2 --threads 1");
  ASSERT_EQ(run.status, 0) << run.text;
  const auto md = read_text(out / "report.md");
  const auto rows = table_rows(md);
  ASSERT_EQ(rows.size(), 2u) << md;
  EXPECT_EQ(rows.at("pan|" + std::string(label(ReportMethod::RansacFilter)))[Frames], "10");
  EXPECT_TRUE(rows.count("pan|" + std::string(label(ReportMethod::FourierMellinThreshold))));
  EXPECT_TRUE(cv::imread((out / "pan_particles.png").string()).data != nullptr);  // ransac has particles

  // A folder without gt.txt: a one-line error naming it, or skipped and listed on the page.
  const auto nogt = dir / "nogt";
  fs::create_directories(nogt);
  fs::copy_file(seq / "frame_000001.png", nogt / "frame_000001.png");
  fs::copy_file(seq / "frame_000002.png", nogt / "frame_000002.png");
  const auto bad = capture(cli + " -q report " + nogt.string() + " -o " + (dir / "bad").string());
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.text.find("egotrack: error: " + nogt.string()), std::string::npos) << bad.text;
  EXPECT_NE(bad.text.find("gt.txt"), std::string::npos) << bad.text;
  const auto skip = capture(cli + " -q report " + seq.string() + " " + nogt.string() + " -o " +
                            (dir / "skip").string() + " --methods ransac --skip-missing --threads 1");
  ASSERT_EQ(skip.status, 0) << skip.text;
  const auto skip_md = read_text(dir / "skip" / "report.md");
  EXPECT_NE(skip_md.find("Skipped inputs"), std::string::npos);
  EXPECT_NE(skip_md.find(nogt.string()), std::string::npos);
  EXPECT_EQ(table_rows(skip_md).size(), 1u);

  const auto unknown = capture(cli + " report " + seq.string() + " -o " + (dir / "u").string() + " --methods sift");
  EXPECT_NE(unknown.status, 0);
  EXPECT_NE(unknown.text.find("sift"), std::string::npos) << unknown.text;
  EXPECT_FALSE(fs::exists(dir / "u" / "report.md"));
}
