// IMU log and intrinsics: rotation helpers, motion composition, F from motion, file formats
// and their InputErrors (file and line named).
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "egotrack/core/error.hpp"
#include "egotrack/core/camera.hpp"
#include "egotrack/io/calibration.hpp"
#include "egotrack/io/imu_log.hpp"
#include "egotrack/registration/imu_prior.hpp"
#include "test_support.hpp"

using namespace egotrack;

namespace {

void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
}

/// Runs fn, expects an InputError whose message contains every fragment.
template <class Fn>
void expect_input_error(Fn&& fn, std::initializer_list<std::string> fragments) {
  try {
    fn();
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
  }
}

cv::Matx33d random_rotation(std::mt19937& rng, double max_angle) {
  std::uniform_real_distribution<double> U(-1, 1);
  cv::Vec3d axis(U(rng), U(rng), U(rng));
  axis *= 1.0 / cv::norm(axis);
  return rotation_from_vector(axis * (max_angle * std::abs(U(rng))));
}

}  // namespace

TEST(Imu, QuaternionRoundTrip) {
  std::mt19937 rng(3);
  for (int i = 0; i < 50; ++i) {
    const cv::Matx33d R = random_rotation(rng, 3.0);
    const cv::Vec4d q = matrix_to_quaternion(R);
    EXPECT_NEAR(cv::norm(q), 1.0, 1e-12);
    EXPECT_GE(q[0], 0.0);
    EXPECT_LT(cv::norm(quaternion_to_matrix(q) - R), 1e-9);
  }
  // A known one: 90 degrees about z maps x to y.
  const cv::Matx33d Rz = quaternion_to_matrix({std::sqrt(0.5), 0, 0, std::sqrt(0.5)});
  const cv::Vec3d y = Rz * cv::Vec3d(1, 0, 0);
  EXPECT_NEAR(y[1], 1.0, 1e-12);
  EXPECT_NEAR(rotation_angle(Rz), CV_PI / 2, 1e-12);
}

TEST(Imu, MotionComposesOverAStride) {
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0, 0.3);
  // Camera poses (R_world_cam, centre) for frames 1..6; samples from their relative motions.
  std::vector<cv::Matx33d> R{cv::Matx33d::eye()};
  std::vector<cv::Vec3d> c{{0, 0, 0}};
  std::vector<ImuSample> samples;
  for (int k = 2; k <= 6; ++k) {
    R.push_back(random_rotation(rng, 0.1) * R.back());
    c.push_back(c.back() + cv::Vec3d(N(rng), N(rng), N(rng)));
    ImuSample s;
    s.frame = k;
    s.q_cur_prev = matrix_to_quaternion(R[k - 1].t() * R[k - 2]);
    s.t_cur_prev = R[k - 1].t() * (c[k - 2] - c[k - 1]);
    samples.push_back(s);
  }
  const auto m = imu_motion(samples, 2, 5);
  ASSERT_TRUE(m.has_value());
  const cv::Matx33d R_true = R[4].t() * R[1];
  const cv::Vec3d t_true = R[4].t() * (c[1] - c[4]);
  EXPECT_LT(cv::norm(m->R_cur_prev - R_true), 1e-9);
  EXPECT_LT(cv::norm(m->t_cur_prev - t_true), 1e-9);
  EXPECT_FALSE(imu_motion(samples, 0, 3).has_value()) << "frame 1's sample is not in the log";
  EXPECT_FALSE(imu_motion(samples, 5, 7).has_value());
  EXPECT_FALSE(imu_motion(samples, 4, 4).has_value());
}

TEST(Imu, FundamentalFromMotionHoldsForProjectedPoints) {
  const cv::Matx33d K(500, 0, 320, 0, 510, 240, 0, 0, 1);
  RelativeMotion m;
  m.R_cur_prev = rotation_from_vector({0.01, -0.03, 0.005});
  m.t_cur_prev = {0.2, -0.05, -0.4};
  const cv::Matx33d F = fundamental_from_motion(K, m);
  EXPECT_NEAR(cv::norm(F), 1.0, 1e-12);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> U(-1, 1);
  double worst = 0, moved = 0;
  for (int i = 0; i < 100; ++i) {
    const cv::Vec3d X(U(rng) * 5, U(rng) * 3, 6 + 20 * (U(rng) + 1));
    const cv::Vec3d a = K * X, b = K * (m.R_cur_prev * X + m.t_cur_prev);
    const cv::Vec3d pa = a * (1 / a[2]), pb = b * (1 / b[2]);
    const cv::Vec3d l = F * pa;
    worst = std::max(worst, std::abs(l.dot(pb)) / std::hypot(l[0], l[1]));
    // A point moved off its epipolar line is far from it.
    const cv::Vec3d off = pb + cv::Vec3d(l[0], l[1], 0) * (5 / std::hypot(l[0], l[1]));
    moved += std::abs(l.dot(off)) / std::hypot(l[0], l[1]);
  }
  EXPECT_LT(worst, 1e-9) << "pixels from the epipolar line";
  EXPECT_NEAR(moved / 100, 5.0, 1e-6);
}

TEST(Imu, CsvRoundTrip) {
  const auto dir = test::scratch("imu_roundtrip");
  std::vector<ImuSample> samples;
  for (int k = 2; k <= 5; ++k) {
    ImuSample s;
    s.frame = k;
    s.q_cur_prev = matrix_to_quaternion(rotation_from_vector({0.001 * k, -0.002, 0.0005}));
    s.t_cur_prev = {0.01 * k, 0.0, -0.4};
    samples.push_back(s);
  }
  write_imu_csv(samples, dir / "imu.csv");
  const auto back = read_imu_csv(dir / "imu.csv");
  ASSERT_EQ(back.size(), samples.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].frame, samples[i].frame);
    EXPECT_LT(cv::norm(back[i].q_cur_prev - samples[i].q_cur_prev), 1e-10);
    EXPECT_LT(cv::norm(back[i].t_cur_prev - samples[i].t_cur_prev), 1e-10);
  }
}

TEST(Imu, CsvErrorsNameFileAndLine) {
  const auto dir = test::scratch("imu_errors");
  const std::string header = "frame,qw,qx,qy,qz,tx,ty,tz\n";
  const std::string row2 = "2,1,0,0,0,0,0,-0.4\n", row3 = "3,1,0,0,0,0,0,-0.4\n";
  const auto missing = dir / "missing_frame.csv";
  write_file(missing, header + row2 + row3 + "5,1,0,0,0,0,0,-0.4\n");
  expect_input_error([&] { (void)read_imu_csv(missing); }, {missing.string() + ":4:", "missing frame 4"});

  const auto columns = dir / "columns.csv";
  write_file(columns, header + row2 + "3,1,0,0,0,0,-0.4\n");
  expect_input_error([&] { (void)read_imu_csv(columns); }, {columns.string() + ":3:", "7 columns, expected 8"});

  const auto number = dir / "number.csv";
  write_file(number, header + "2,1,0,0,0,0,abc,-0.4\n");
  expect_input_error([&] { (void)read_imu_csv(number); }, {number.string() + ":2:", "column 7", "not a number"});

  const auto norm = dir / "norm.csv";
  write_file(norm, header + "2,2,0,0,0,0,0,-0.4\n");
  expect_input_error([&] { (void)read_imu_csv(norm); }, {norm.string() + ":2:", "quaternion"});

  const auto back = dir / "backwards.csv";
  write_file(back, header + row3 + row2);
  expect_input_error([&] { (void)read_imu_csv(back); }, {back.string() + ":3:", "does not increase"});

  const auto head = dir / "header.csv";
  write_file(head, "frame,qw,qx,qy,qz,tx\n" + row2);
  expect_input_error([&] { (void)read_imu_csv(head); }, {head.string() + ":1:", "header"});

  expect_input_error([&] { (void)read_imu_csv(dir / "nope.csv"); }, {(dir / "nope.csv").string(), "cannot open"});
  const auto empty = dir / "empty.csv";
  write_file(empty, header);
  expect_input_error([&] { (void)read_imu_csv(empty); }, {empty.string(), "no samples"});
}

TEST(Imu, IntrinsicsRoundTripAndErrors) {
  const auto dir = test::scratch("imu_intrinsics");
  const cv::Matx33d K(502.3, 0, 319.5, 0, 501.9, 239.5, 0, 0, 1);
  write_intrinsics(K, {640, 480}, dir / "K.yaml");
  EXPECT_LT(cv::norm(read_intrinsics(dir / "K.yaml") - K), 1e-12);
  cv::Size size;
  (void)read_intrinsics(dir / "K.yaml", &size);
  EXPECT_EQ(size, cv::Size(640, 480));

  // XML and JSON (read by FileStorage, YAML by yaml-cpp) round-trip the same way.
  for (const char* name : {"K.xml", "K.json"}) {
    write_intrinsics(K, {640, 480}, dir / name);
    cv::Size other;
    EXPECT_LT(cv::norm(read_intrinsics(dir / name, &other) - K), 1e-12) << name;
    EXPECT_EQ(other, cv::Size(640, 480)) << name;
  }

  // OpenCV calibration output uses camera_matrix (and has no image size here).
  {
    cv::FileStorage fs((dir / "calib.yaml").string(), cv::FileStorage::WRITE);
    fs << "camera_matrix" << cv::Mat(K);
  }
  EXPECT_LT(cv::norm(read_intrinsics(dir / "calib.yaml", &size) - K), 1e-12);
  EXPECT_TRUE(size.empty());

  const auto broken = dir / "broken.yaml";
  write_file(broken, "%YAML:1.0\n---\nK: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                     "   data: [ 500., 0., 319.5, 0., 500.\n  : 239.5 ]\n");
  expect_input_error([&] { (void)read_intrinsics(broken); }, {broken.string() + ":8:", "does not parse"});

  const auto garbage = dir / "garbage.yaml";
  write_file(garbage, "this is { not a file\n");
  expect_input_error([&] { (void)read_intrinsics(garbage); }, {garbage.string(), "does not parse"});

  const auto nokey = dir / "nokey.yaml";
  write_file(nokey, "%YAML:1.0\n---\nfocal: 500\n");
  expect_input_error([&] { (void)read_intrinsics(nokey); }, {nokey.string(), "no key 'K'"});

  const auto shape = dir / "shape.yaml";
  {
    cv::FileStorage fs(shape.string(), cv::FileStorage::WRITE);
    fs << "K" << cv::Mat(cv::Matx22d(1, 0, 0, 1));
  }
  expect_input_error([&] { (void)read_intrinsics(shape); }, {shape.string(), "2x2", "expected 3x3"});

  // A declared size far beyond 3x3 is refused before OpenCV allocates it (fuzz_sensors found
  // a file that asked for 48 GB).
  const auto huge = dir / "huge.yaml";
  write_file(huge, "%YAML:1.0\n---\nK: !!opencv-matrix\n   rows: 3\n   cols: 1000000000\n   dt: d\n"
                   "   data: [ 500., 0., 319.5, 0., 500., 239.5, 0., 0., 1. ]\n");
  expect_input_error([&] { (void)read_intrinsics(huge); }, {huge.string(), "3x1000000000", "expected 3x3"});
  expect_input_error([&] { (void)read_stereo_calib(huge); }, {huge.string(), "3x1000000000", "expected 3x3"});

  // A malformed file on which OpenCV's parser throws std::length_error, not cv::Exception
  // (fuzz_sensors; it ended the program): an InputError like any other parse failure.
  const auto length = dir / "length.yaml";
  const char bytes[] =
      "%YAML:1.0\n---\nK: !!opencv-matrix\n   rows: 3\n   :olcs 3\n   dt: d\n   data: [ 5.0229938467759688e+01, 0., "
      "3&1500000000000000e+01, 0.,\n       5.0229938467581770e+01, 2.35000000000000\x00\x08"
      "e+01, 0., 0N8egotrack10Inpe: 1.2000\xc7"
      "00000000000e-01\nwcols: 32\nhe\xab"
      "rat: 48\n";
  write_file(length, std::string(bytes, sizeof bytes - 1));
  expect_input_error([&] { (void)read_intrinsics(length); }, {length.string(), "does not parse"});
  expect_input_error([&] { (void)read_stereo_calib(length); }, {length.string(), "does not parse"});

  // OpenCV 4.6's FileStorage never returns on this file (fuzz_sensors); YAML is read with
  // yaml-cpp, so it is a parse error naming the file.
  const auto hang = dir / "hang.yaml";
  write_file(hang, "%YAML:1.\n  s:3\n----\n");
  expect_input_error([&] { (void)read_intrinsics(hang); }, {hang.string(), "does not parse"});
  expect_input_error([&] { (void)read_stereo_calib(hang); }, {hang.string(), "does not parse"});

  const auto notk = dir / "notk.yaml";
  {
    cv::FileStorage fs(notk.string(), cv::FileStorage::WRITE);
    fs << "K" << cv::Mat(cv::Matx33d(500, 0, 320, 0, -500, 240, 0, 0, 1));
  }
  expect_input_error([&] { (void)read_intrinsics(notk); }, {notk.string(), "not a camera matrix"});
  expect_input_error([&] { (void)read_intrinsics(dir / "absent.yaml"); }, {"absent.yaml", "cannot open"});
}
