// libFuzzer target: the YAML configuration loader (parse, every key's type and bounds).
#include <string_view>

#include "egotrack/config.hpp"
#include "egotrack/core/error.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const egotrack::Config c = egotrack::parse_config_yaml(text, "fuzz.yaml");
    // What was accepted must dump and read back.
    (void)egotrack::parse_config_yaml(egotrack::dump_config_yaml(c), "dump");
  } catch (const egotrack::ConfigError&) {
  } catch (const egotrack::InputError&) {
  }
  return 0;
}
