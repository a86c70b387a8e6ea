// libFuzzer target: the ego-motion CSV reader.
#include "egotrack/core/error.hpp"
#include "egotrack/io/ego_csv.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = egotrack::fuzz::write_input("ego.csv", data, size);
  try {
    (void)egotrack::read_ego_csv(path);
  } catch (const egotrack::InputError&) {
  }
  return 0;
}
