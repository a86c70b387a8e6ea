// libFuzzer target: the image decode path of a frame folder (FrameSequence over one file,
// PNG or JPEG by the first byte), strict and not.
#include <filesystem>

#include "egotrack/core/error.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto dir = egotrack::fuzz::scratch_dir() / "frames";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const bool jpeg = (data[0] & 1) != 0;
  const auto name = std::filesystem::path("frames") / (jpeg ? "frame_000001.jpg" : "frame_000001.png");
  (void)egotrack::fuzz::write_input(name.string(), data + 1, size - 1);
  for (const bool strict : {false, true}) {
    try {
      egotrack::FrameSequenceOptions o;
      o.strict = strict;
      egotrack::FrameSequence seq(dir, o);
      seq.set_warning_handler([](const std::string&) {});
      while (seq.next()) {
      }
    } catch (const egotrack::InputError&) {
    } catch (const egotrack::ConfigError&) {
    }
  }
  return 0;
}
