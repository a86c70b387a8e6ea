// MOTChallenge and ego-CSV formats: round trips, malformed rows, temp-name-and-rename.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/atomic_file.hpp"
#include "egotrack/io/ego_csv.hpp"
#include "egotrack/io/mot.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "test_support.hpp"

using namespace egotrack;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

std::string input_error(const fs::path& p, bool ego = false) {
  try {
    if (ego) (void)read_ego_csv(p);
    else (void)read_mot(p);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

BoxRecord rec(int frame, int id, double x, double y, double w, double h, double conf = 1.0, int cls = 1) {
  BoxRecord r;
  r.frame = frame;
  r.id = id;
  r.box = {x, y, w, h};
  r.confidence = conf;
  r.object_class = cls;
  return r;
}

}  // namespace

TEST(Io, MotResultsRoundTrip) {
  const auto dir = test::scratch("io_mot");
  const std::vector<BoxRecord> in{rec(1, 1, 10.25, 20.5, 30.75, 40, 0.875, -1), rec(1, 2, 0, 0, 5.5, 6.5, 0.5, -1),
                                  rec(3, 1, 12.345, 21.999, 30, 40.004, 1.0, -1)};
  write_mot(dir / "tracks.txt", in);
  EXPECT_FALSE(fs::exists(dir / "tracks.txt.part"));
  const std::string text = slurp(dir / "tracks.txt");
  EXPECT_EQ(text.substr(0, text.find('\n')), "1,1,10.25,20.50,30.75,40.00,0.8750,-1,-1,-1");
  const auto out = read_mot(dir / "tracks.txt");
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(out[i].frame, in[i].frame);
    EXPECT_EQ(out[i].id, in[i].id);
    EXPECT_NEAR(out[i].box.x, in[i].box.x, 0.005);
    EXPECT_NEAR(out[i].box.y, in[i].box.y, 0.005);
    EXPECT_NEAR(out[i].box.width, in[i].box.width, 0.005);
    EXPECT_NEAR(out[i].box.height, in[i].box.height, 0.005);
    EXPECT_NEAR(out[i].confidence, in[i].confidence, 5e-5);
    EXPECT_EQ(out[i].object_class, -1);
  }
}

TEST(Io, MotGroundTruthRoundTripAndMot17) {
  const auto dir = test::scratch("io_gt");
  const std::vector<BoxRecord> in{rec(1, 1, 1, 2, 3, 4), rec(2, 7, 5.5, 6.25, 7, 8, 0, 3)};
  write_ground_truth(dir / "gt.txt", in);
  EXPECT_EQ(slurp(dir / "gt.txt"), "1,1,1.00,2.00,3.00,4.00,1,1,1\n2,7,5.50,6.25,7.00,8.00,0,3,1\n");
  const auto out = read_mot(dir / "gt.txt");
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[1].id, 7);
  EXPECT_EQ(out[1].confidence, 0.0);
  EXPECT_EQ(out[1].object_class, 3);
  EXPECT_EQ(out[1].box, cv::Rect2d(5.5, 6.25, 7, 8));
  // MOT17 ground truth: visibility in column 9, spaces and CRLF allowed, comments skipped.
  write_text(dir / "mot17.txt", "# comment\r\n1, 2, 912, 484, 97, 109, 0, 7, 1\r\n\r\n2,3,1338,418,167,379,1,1,0.86173\r\n");
  const auto m17 = read_mot(dir / "mot17.txt");
  ASSERT_EQ(m17.size(), 2u);
  EXPECT_EQ(m17[0].object_class, 7);
  EXPECT_EQ(m17[0].confidence, 0);
  EXPECT_EQ(m17[1].box, cv::Rect2d(1338, 418, 167, 379));
}

TEST(Io, MalformedMotRowsNameFileAndLine) {
  const auto dir = test::scratch("io_bad");
  const std::string good = "1,1,1,2,3,4,1,-1,-1,-1\n";
  const std::vector<std::pair<std::string, std::string>> cases{
      {"1,1,1,2,3\n", "columns"},                   // too few columns
      {"1,1,1,2,3,4,1,-1,-1,-1,9\n", "columns"},   // too many
      {"x,1,1,2,3,4,1,-1,-1,-1\n", "frame"},       // not a number
      {"1,1,1,2,abc,4,1,-1,-1,-1\n", "width"},
      {"1.5,1,1,2,3,4,1,-1,-1,-1\n", "integer"},
      {"0,1,1,2,3,4,1,-1,-1,-1\n", "frames count from 1"},
      {"1,1,1,2,-3,4,1,-1,-1,-1\n", "negative"},
      {"1,1,1,2,3,4,,-1,-1,-1\n", "confidence"},
  };
  for (const auto& [row, problem] : cases) {
    const auto file = dir / "bad.txt";
    write_text(file, good + "\n" + row);
    const std::string e = input_error(file);
    EXPECT_NE(e.find(file.string() + ":3:"), std::string::npos) << row << " -> " << e;
    EXPECT_NE(e.find(problem), std::string::npos) << row << " -> " << e;
  }
  const std::string missing = input_error(dir / "none.txt");
  EXPECT_NE(missing.find("none.txt"), std::string::npos);
}

TEST(Io, EgoCsvRoundTrip) {
  const auto dir = test::scratch("io_ego");
  std::vector<EgoCsvRow> in;
  {
    EgoCsvWriter w(dir / "ego.csv");
    EgoMotion m;
    m.ok = true;
    m.inliers = 123;
    m.rms = 0.0312345;
    m.warp.model = WarpModelKind::Homography;
    m.warp.params = {1.01, 0.002, -3.25, -0.001, 0.995, 1.5, 1.2e-5, -3.4e-6, 0, 0};
    m.warp.H_cur_prev = cv::Matx33d(1.01, 0.002, -3.25, -0.001, 0.995, 1.5, 1.2e-5, -3.4e-6, 1);
    w.write(2, m);
    EgoMotion bad;  // not ok: identity affine
    bad.warp = Warp::identity(WarpModelKind::PseudoPerspective);
    w.write(3, bad);
    EgoMotion pp;
    pp.ok = true;
    pp.warp.model = WarpModelKind::PseudoPerspective;
    pp.warp.params = {1, 0.01, 2, 1e-6, 2e-6, -0.01, 1, -1, 3e-6, 4e-6};
    pp.warp.H_cur_prev = cv::Matx33d(1, 0.01, 2, -0.01, 1, -1, 1e-8, 2e-8, 1);
    w.write(4, pp);
    EXPECT_TRUE(fs::exists(dir / "ego.csv.part"));
    w.close();
  }
  EXPECT_FALSE(fs::exists(dir / "ego.csv.part"));
  const std::string text = slurp(dir / "ego.csv");
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "frame,model,ok,inliers,rms,h11,h12,h13,h21,h22,h23,h31,h32,h33,a0,a1,a2,a3,a4,a5,a6,a7,a8,a9");
  const auto rows = read_ego_csv(dir / "ego.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].frame, 2);
  EXPECT_EQ(rows[0].model, WarpModelKind::Homography);
  EXPECT_TRUE(rows[0].ok);
  EXPECT_EQ(rows[0].inliers, 123);
  EXPECT_NEAR(rows[0].rms, 0.0312345, 1e-7);
  EXPECT_NEAR(rows[0].warp.params[6], 1.2e-5, 1e-15);
  EXPECT_NEAR(rows[0].warp.H_cur_prev(0, 2), -3.25, 1e-12);
  const cv::Point2d p = rows[0].warp.map({100, 50});
  EgoMotion ref;
  ref.warp.model = WarpModelKind::Homography;
  ref.warp.params = {1.01, 0.002, -3.25, -0.001, 0.995, 1.5, 1.2e-5, -3.4e-6, 0, 0};
  EXPECT_NEAR(p.x, ref.warp.map({100, 50}).x, 1e-9);
  EXPECT_FALSE(rows[1].ok);
  EXPECT_EQ(rows[2].model, WarpModelKind::PseudoPerspective);
  EXPECT_EQ(rows[2].warp.params, (std::array<double, 10>{1, 0.01, 2, 1e-6, 2e-6, -0.01, 1, -1, 3e-6, 4e-6}));
  EXPECT_NEAR(rows[2].warp.H_cur_prev(2, 1), 2e-8, 1e-18);
}

TEST(Io, EgoCsvWithoutParamColumns) {
  const auto dir = test::scratch("io_ego_short");
  write_text(dir / "e.csv",
             "frame,model,ok,inliers,rms,h11,h12,h13,h21,h22,h23,h31,h32,h33\n"
             "2,affine,1,50,0.1,1,0,2.5,0,1,-1,0,0,1\n"
             "3,similarity,1,50,0.1,0.99,-0.01,1,0.01,0.99,2,0,0,1\n");
  const auto rows = read_ego_csv(dir / "e.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_NEAR(rows[0].warp.map({10, 10}).x, 12.5, 1e-12);
  EXPECT_NEAR(rows[1].warp.map({10, 0}).y, 2.1, 1e-12);
}

TEST(Io, MalformedEgoCsvNamesFileAndLine) {
  const auto dir = test::scratch("io_ego_bad");
  const std::string header = "frame,model,ok,inliers,rms,h11,h12,h13,h21,h22,h23,h31,h32,h33\n";
  const std::string good = "2,affine,1,50,0.1,1,0,2.5,0,1,-1,0,0,1\n";
  const std::vector<std::pair<std::string, std::string>> cases{
      {"3,affine,1,50,0.1,1,0,2.5,0,1,-1,0,0\n", "columns"},
      {"3,warpy,1,50,0.1,1,0,2.5,0,1,-1,0,0,1\n", "model"},
      {"3,affine,2,50,0.1,1,0,2.5,0,1,-1,0,0,1\n", "ok"},
      {"3,affine,1,50,0.1,1,0,nan?,0,1,-1,0,0,1\n", "not a number"},
      {"3,bilinear,1,50,0.1,1,0,2.5,0,1,-1,0,0,1\n", "a0..a9"},
  };
  for (const auto& [row, problem] : cases) {
    write_text(dir / "e.csv", header + good + row);
    const std::string e = input_error(dir / "e.csv", true);
    EXPECT_NE(e.find((dir / "e.csv").string() + ":3:"), std::string::npos) << row << " -> " << e;
    EXPECT_NE(e.find(problem), std::string::npos) << row << " -> " << e;
  }
  write_text(dir / "e.csv", "frame,model,nonsense\n" + good);
  const std::string e = input_error(dir / "e.csv", true);
  EXPECT_NE(e.find((dir / "e.csv").string() + ":1:"), std::string::npos) << e;
  EXPECT_NE(e.find("header"), std::string::npos) << e;
}

TEST(Io, AtomicFileKeepsPartOfAnInterruptedRunAndCommitsOnClose) {
  const auto dir = test::scratch("io_atomic");
  const auto target = dir / "tracks.txt";
  write_text(target, "old complete file\n");
  try {
    MotWriter w(target);
    w.write(rec(1, 1, 1, 2, 3, 4));
    w.flush();
    // The complete file is untouched while we write; the rows so far are on disk.
    EXPECT_EQ(slurp(target), "old complete file\n");
    EXPECT_EQ(slurp(dir / "tracks.txt.part"), "1,1,1.00,2.00,3.00,4.00,1.0000,-1,-1,-1\n");
    w.write(rec(2, 1, 1, 2, 3, 4));
    throw std::runtime_error("interrupted");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(slurp(target), "old complete file\n");  // never replaced by an incomplete file
  EXPECT_EQ(read_mot(dir / "tracks.txt.part").size(), 2u);  // the interrupted run's data
  {
    MotWriter w(target);
    w.write(rec(5, 2, 1, 2, 3, 4));
    w.close();
    w.close();  // idempotent
    EXPECT_THROW(w.write(rec(6, 2, 1, 2, 3, 4)), std::logic_error);
  }
  EXPECT_FALSE(fs::exists(dir / "tracks.txt.part"));
  ASSERT_EQ(read_mot(target).size(), 1u);
  EXPECT_EQ(read_mot(target)[0].frame, 5);
  EXPECT_THROW(MotWriter(dir / "no" / "such" / "folder.txt"), InputError);
}

TEST(Io, WriteSyntheticWritesReadableFiles) {
  const auto dir = test::scratch("io_synth");
  SynthConfig c;
  c.frames = 8;
  const auto seq = generate_synthetic(c);
  // A longer earlier run in the same folder: its extra frames must not survive.
  SynthConfig longer = c;
  longer.frames = 12;
  write_synthetic(generate_synthetic(longer), dir / "seq", {.extension = "jpg"});
  write_synthetic(generate_synthetic(longer), dir / "seq");
  write_text(dir / "seq" / "frame_notes.txt", "kept");
  write_synthetic(seq, dir / "seq");
  EXPECT_TRUE(fs::exists(dir / "seq" / "frame_notes.txt"));
  const auto files = FrameSequence::list_images(dir / "seq");
  ASSERT_EQ(files.size(), 8u);
  EXPECT_EQ(files.front().filename(), "frame_000001.png");
  const cv::Mat first = cv::imread(files.front().string());
  EXPECT_EQ(cv::norm(first, seq.frames.front().color, cv::NORM_INF), 0);  // PNG is lossless
  const auto gt = read_mot(dir / "seq" / "gt.txt");
  ASSERT_EQ(gt.size(), seq.ground_truth.size());
  for (std::size_t i = 0; i < gt.size(); ++i) {
    EXPECT_EQ(gt[i].frame, seq.ground_truth[i].frame);
    EXPECT_EQ(gt[i].id, seq.ground_truth[i].id);
    EXPECT_NEAR(gt[i].box.x, seq.ground_truth[i].box.x, 0.005);
    EXPECT_EQ(gt[i].object_class, 1);
  }
  const auto ego = read_ego_csv(dir / "seq" / "ego_gt.csv");
  ASSERT_EQ(ego.size(), 7u);
  for (std::size_t i = 0; i < ego.size(); ++i) {
    EXPECT_EQ(ego[i].frame, static_cast<int>(i) + 2);
    EXPECT_TRUE(ego[i].ok);
    EXPECT_EQ(ego[i].model, seq.ego_truth[i].model);
    const cv::Point2d a = ego[i].warp.map({300, 200}), b = seq.ego_truth[i].map({300, 200});
    EXPECT_NEAR(a.x, b.x, 1e-6);
    EXPECT_NEAR(a.y, b.y, 1e-6);
  }
}

// The shared real data's ground truth (MOT17 with visibility, DAVIS/FBMS in our gt form).
TEST(Io, ReadsSharedGroundTruth) {
  const auto data = test::shared_data_dir();
  if (data.empty()) GTEST_SKIP() << "no shared data";
  int files = 0;
  for (const auto& p : {data / "mot17-mini" / "MOT17-05-FRCNN" / "gt" / "gt.txt", data / "davis" / "car-shadow" / "gt.txt",
                        data / "fbms-bear02" / "gt.txt"}) {
    if (!fs::exists(p)) continue;
    ++files;
    const auto rows = read_mot(p);
    EXPECT_FALSE(rows.empty()) << p;
    for (const auto& r : rows) {
      EXPECT_GE(r.frame, 1) << p;
      EXPECT_GT(r.box.width, 0) << p;
      EXPECT_GE(r.object_class, 1) << p;  // 9-column gt rows carry a class
    }
  }
  if (files == 0) GTEST_SKIP() << "no ground-truth files found";
}
