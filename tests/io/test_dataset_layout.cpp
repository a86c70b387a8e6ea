// Datasets as downloaded (io/dataset_layout.hpp): each layout recognised as a sequence and as
// a root from a small generated copy of it (not the datasets), its ground truth found and
// read, MOTChallenge's ignore flags honoured by evaluate(), a malformed seqinfo.ini refused.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/evaluation/metrics.hpp"
#include "egotrack/io/dataset_layout.hpp"
#include "test_support.hpp"

using namespace egotrack;
namespace fs = std::filesystem;

namespace {

void write_text(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

/// `count` small images named by `pattern` (fmt-like "%06d") from `first`.
void write_frames(const fs::path& dir, int count, int first, const char* pattern, cv::Size size = {32, 24}) {
  fs::create_directories(dir);
  for (int i = 0; i < count; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, pattern, first + i);
    cv::Mat image(size, CV_8UC3, cv::Scalar(10 * i, 20, 30));
    ASSERT_TRUE(cv::imwrite((dir / name).string(), image));
  }
}

std::string seqinfo(const std::string& name, int width = 32, int height = 24) {
  return "[Sequence]\nname=" + name + "\nimDir=img1\nframeRate=14\nseqLength=3\nimWidth=" + std::to_string(width) +
         "\nimHeight=" + std::to_string(height) + "\nimExt=.jpg\n";
}

/// A MOTChallenge sequence folder: seqinfo.ini, img1/000001.jpg.., gt/gt.txt.
fs::path make_mot(const fs::path& dir, const std::string& name) {
  write_text(dir / "seqinfo.ini", seqinfo(name));
  write_frames(dir / "img1", 3, 1, "%06d.jpg");
  // One considered pedestrian, one row with flag 0 (ignore), one of class 7 (static person).
  write_text(dir / "gt" / "gt.txt",
             "1,1,2,2,10,10,1,1,1\n2,1,3,2,10,10,1,1,1\n1,2,18,8,8,8,0,1,1\n2,3,18,8,8,8,1,7,1\n");
  return dir;
}

std::string expect_input_error(const fs::path& p) {
  try {
    (void)resolve_dataset(p);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << p << ": no InputError";
  return {};
}

}  // namespace

TEST(DatasetLayout, MotSequenceAndRoot) {
  const auto root = test::scratch("layout/mot/train");
  make_mot(root / "MOT17-09-SDP", "MOT17-09-SDP");
  make_mot(root / "MOT17-02-SDP", "MOT17-02-SDP");

  const DatasetInput one = resolve_dataset(root / "MOT17-09-SDP");
  ASSERT_FALSE(one.root);
  ASSERT_EQ(one.sequences.size(), 1u);
  const DatasetSequence& s = one.sequences.front();
  EXPECT_EQ(one.layout, DatasetLayout::Mot);
  EXPECT_EQ(s.name, "MOT17-09-SDP");
  EXPECT_EQ(s.frames, root / "MOT17-09-SDP" / "img1");
  EXPECT_DOUBLE_EQ(s.fps, 14.0);
  EXPECT_EQ(s.size, cv::Size(32, 24));
  EXPECT_EQ(s.length, 3);
  EXPECT_EQ(s.gt, root / "MOT17-09-SDP" / "gt" / "gt.txt");
  EXPECT_EQ(s.gt_format, GroundTruthFormat::Mot);

  const DatasetInput all = resolve_dataset(root);
  ASSERT_TRUE(all.root);
  EXPECT_EQ(all.layout, DatasetLayout::Mot);
  ASSERT_EQ(all.sequences.size(), 2u);
  EXPECT_EQ(all.sequences[0].name, "MOT17-02-SDP");  // a stable, sorted order (sharding)
  EXPECT_EQ(all.sequences[1].name, "MOT17-09-SDP");
  EXPECT_TRUE(is_dataset_root_any(root));
  EXPECT_FALSE(is_dataset_root_any(root / "MOT17-09-SDP"));
}

TEST(DatasetLayout, MotIgnoreFlagsHonouredByEvaluate) {
  const auto dir = make_mot(test::scratch("layout/mot_ignore/SEQ"), "SEQ");
  const DatasetSequence s = resolve_dataset(dir).sequences.front();
  const auto gt = read_sequence_ground_truth(s);
  ASSERT_EQ(gt.size(), 4u);
  // Results on the pedestrian and on both ignore regions (flag 0 in frame 1, class 7 in frame 2).
  struct Row {
    int frame, id;
    cv::Rect2d box;
  };
  std::vector<BoxRecord> results;
  for (const Row& row : {Row{1, 5, {2, 2, 10, 10}}, Row{2, 5, {3, 2, 10, 10}}, Row{1, 6, {18, 8, 8, 8}},
                         Row{2, 6, {18, 8, 8, 8}}}) {
    BoxRecord r;
    r.frame = row.frame;
    r.id = row.id;
    r.box = row.box;
    r.object_class = -1;
    results.push_back(r);
  }
  const EvaluationReport report = evaluate(gt, results);
  EXPECT_EQ(report.ignored_gt, 2);
  EXPECT_EQ(report.ignored_results, 2);
  EXPECT_EQ(report.detection.gt, 2);
  EXPECT_EQ(report.detection.tp, 2);
  EXPECT_EQ(report.detection.fp, 0);  // boxes on ignore regions are not false positives
}

TEST(DatasetLayout, MalformedSeqinfoIsOneClearError) {
  const auto base = test::scratch("layout/mot_bad");
  struct Case {
    const char* name;
    std::string ini;
    const char* says;
  };
  for (const Case& c : {Case{"no_section", "name=x\nframeRate=10\n", "no [Sequence]"},
                        Case{"no_rate", "[Sequence]\nname=x\nimWidth=32\nimHeight=24\n", "no frameRate"},
                        Case{"bad_rate", "[Sequence]\nframeRate=fast\nimWidth=32\nimHeight=24\n", ":2:"},
                        Case{"zero_width", "[Sequence]\nframeRate=10\nimWidth=0\nimHeight=24\n", "imWidth"},
                        Case{"no_equals", "[Sequence]\nframeRate 10\n", "key=value"}}) {
    const auto dir = base / c.name;
    write_text(dir / "seqinfo.ini", c.ini);
    write_frames(dir / "img1", 2, 1, "%06d.jpg");
    const std::string what = expect_input_error(dir);
    EXPECT_NE(what.find("seqinfo.ini"), std::string::npos) << c.name << ": " << what;
    EXPECT_NE(what.find(c.says), std::string::npos) << c.name << ": " << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << c.name << ": one line: " << what;
  }
}

TEST(DatasetLayout, KittiSequenceFolderAndRoots) {
  const auto root = test::scratch("layout/kitti/training");
  write_frames(root / "image_02" / "0000", 3, 0, "%06d.png");
  write_frames(root / "image_02" / "0001", 2, 0, "%06d.png");
  write_text(root / "label_02" / "0000.txt",
             "0 0 Pedestrian 0 0 -10 2.0 3.0 12.0 20.0 1 1 1 1 1 1 1\n"
             "0 -1 DontCare -1 -1 -10 20.0 2.0 30.0 10.0 -1 -1 -1 -1000 -1000 -1000 -10\n"
             "2 1 Car 0 0 -10 1.5 1.0 9.5 6.0 1 1 1 1 1 1 1\n");

  const DatasetInput one = resolve_dataset(root / "image_02" / "0000");
  ASSERT_FALSE(one.root);
  const DatasetSequence& s = one.sequences.front();
  EXPECT_EQ(s.layout, DatasetLayout::Kitti);
  EXPECT_EQ(s.name, "0000");
  EXPECT_EQ(s.gt, root / "label_02" / "0000.txt");
  EXPECT_DOUBLE_EQ(s.fps, 10.0);
  const auto gt = read_sequence_ground_truth(s);
  ASSERT_EQ(gt.size(), 3u);
  EXPECT_EQ(gt[0].frame, 1);  // KITTI counts from 0, MOT from 1
  EXPECT_EQ(gt[0].object_class, 1);
  EXPECT_EQ(gt[0].box, cv::Rect2d(2, 3, 10, 17));
  EXPECT_DOUBLE_EQ(gt[1].confidence, 0.0);  // DontCare: an ignore region
  EXPECT_EQ(gt[2].frame, 3);
  EXPECT_EQ(gt[2].object_class, 3);

  for (const fs::path& p : {root, root / "image_02"}) {
    const DatasetInput all = resolve_dataset(p);
    ASSERT_TRUE(all.root) << p;
    EXPECT_EQ(all.layout, DatasetLayout::Kitti);
    ASSERT_EQ(all.sequences.size(), 2u);
    EXPECT_EQ(all.sequences[0].name, "0000");
    EXPECT_EQ(all.sequences[1].name, "0001");
    EXPECT_FALSE(all.sequences[0].gt.empty());
    EXPECT_TRUE(all.sequences[1].gt.empty());  // no label file: no ground truth, still a sequence
  }
}

TEST(DatasetLayout, DavisRootAndMasks) {
  const auto root = test::scratch("layout/davis/DAVIS");
  write_frames(root / "JPEGImages" / "480p" / "bear", 2, 0, "%05d.jpg");
  write_frames(root / "JPEGImages" / "480p" / "camel", 2, 0, "%05d.jpg");
  const auto masks = root / "Annotations" / "480p" / "bear";
  fs::create_directories(masks);
  for (int i = 0; i < 2; ++i) {
    cv::Mat m(24, 32, CV_8UC3, cv::Scalar::all(0));
    cv::rectangle(m, cv::Rect(2 + i, 3, 5, 6), cv::Scalar(0, 0, 128), cv::FILLED);  // object 1
    if (i == 1) cv::rectangle(m, cv::Rect(20, 10, 4, 4), cv::Scalar(0, 128, 0), cv::FILLED);  // object 2
    char name[16];
    std::snprintf(name, sizeof name, "%05d.png", i);
    ASSERT_TRUE(cv::imwrite((masks / name).string(), m));
  }
  for (const fs::path& p : {root, root / "JPEGImages" / "480p"}) {
    const DatasetInput all = resolve_dataset(p);
    ASSERT_TRUE(all.root) << p;
    EXPECT_EQ(all.layout, DatasetLayout::Davis);
    ASSERT_EQ(all.sequences.size(), 2u);
    EXPECT_EQ(all.sequences[0].name, "bear");
    EXPECT_EQ(all.sequences[0].gt_format, GroundTruthFormat::DavisMasks);
    EXPECT_TRUE(all.sequences[1].gt.empty());
  }
  const DatasetInput one = resolve_dataset(root / "JPEGImages" / "480p" / "bear");
  ASSERT_FALSE(one.root);
  EXPECT_EQ(one.layout, DatasetLayout::Davis);
  const auto gt = read_sequence_ground_truth(one.sequences.front());
  ASSERT_EQ(gt.size(), 3u);
  EXPECT_EQ(gt[0].frame, 1);
  EXPECT_EQ(gt[0].box, cv::Rect2d(2, 3, 5, 6));
  EXPECT_EQ(gt[1].frame, 2);
  EXPECT_EQ(gt[1].id, gt[0].id);  // the same colour keeps its id
  EXPECT_EQ(gt[1].box, cv::Rect2d(3, 3, 5, 6));
  EXPECT_NE(gt[2].id, gt[0].id);
}

TEST(DatasetLayout, ParseRoot) {
  const auto root = test::scratch("layout/parse/PARSE-27k");
  write_text(root / "annotations.sqlite3", "");  // not read: PARSE has no track ids
  write_frames(root / "sequences" / "10", 2, 1, "%06d.png");
  write_frames(root / "sequences" / "2", 2, 1, "%06d.png");
  const DatasetInput all = resolve_dataset(root);
  ASSERT_TRUE(all.root);
  EXPECT_EQ(all.layout, DatasetLayout::Parse);
  ASSERT_EQ(all.sequences.size(), 2u);
  EXPECT_EQ(all.sequences[0].name, "2");  // natural order
  EXPECT_EQ(all.sequences[1].name, "10");
  EXPECT_TRUE(all.sequences[0].gt.empty());
}

TEST(DatasetLayout, PlainFoldersAndErrors) {
  const auto root = test::scratch("layout/plain");
  write_frames(root / "a", 2, 1, "%03d.png");
  write_text(root / "a" / "gt.txt", "1,1,1,1,4,4,1,1,1\n");
  write_frames(root / "b", 2, 1, "%03d.png");
  const DatasetInput all = resolve_dataset(root);
  ASSERT_TRUE(all.root);
  EXPECT_EQ(all.layout, DatasetLayout::Plain);
  ASSERT_EQ(all.sequences.size(), 2u);
  EXPECT_EQ(all.sequences[0].gt, root / "a" / "gt.txt");
  const DatasetInput one = resolve_dataset(root / "b");
  EXPECT_FALSE(one.root);
  EXPECT_EQ(one.sequences.front().frames, root / "b");

  fs::create_directories(root / "empty" / "sub");
  EXPECT_NE(expect_input_error(root / "empty").find("no frames"), std::string::npos);
  EXPECT_NE(expect_input_error(root / "missing").find("no such"), std::string::npos);
}
