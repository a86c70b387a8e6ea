// libFuzzer target: the IMU log, intrinsics and stereo calibration readers; the first byte
// picks the reader, the rest is the file.
#include "egotrack/core/error.hpp"
#include "egotrack/io/calibration.hpp"
#include "egotrack/io/imu_log.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const int which = data[0] % 3;
  const auto path = egotrack::fuzz::write_input(which == 0 ? "imu.csv" : "calib.yaml", data + 1, size - 1);
  try {
    if (which == 0) (void)egotrack::read_imu_csv(path);
    cv::Size image_size;
    if (which == 1) (void)egotrack::read_intrinsics(path, &image_size);
    if (which == 2) (void)egotrack::read_stereo_calib(path);
  } catch (const egotrack::InputError&) {
  } catch (const egotrack::ConfigError&) {
  }
  return 0;
}
