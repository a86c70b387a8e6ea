// libFuzzer target: the MOTChallenge box reader (tracks, detections, ground truth).
#include "egotrack/core/error.hpp"
#include "egotrack/io/mot.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = egotrack::fuzz::write_input("gt.txt", data, size);
  try {
    (void)egotrack::read_mot(path);
  } catch (const egotrack::InputError&) {
    // Malformed input must end here, as an error naming the file.
  }
  return 0;
}
