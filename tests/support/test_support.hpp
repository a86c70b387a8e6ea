#pragma once
// Shared helpers for the tests: where the bundled sample and the shared data live.

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <sys/wait.h>

namespace egotrack::test {

/// True in the sanitizer builds (ASan/UBSan, TSan): their runtimes reserve terabytes of
/// address space, so `ulimit -v` stops them at start, and they run several times slower.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif
#else
inline constexpr bool kSanitized = false;
#endif

inline std::filesystem::path source_dir() { return EGOTRACK_SOURCE_DIR; }
inline std::filesystem::path binary_dir() { return EGOTRACK_BINARY_DIR; }
/// The bundled sample shipped in data/.
inline std::filesystem::path sample_dir() { return source_dir() / "data" / "sample"; }
/// ../shared/data beside the checkout; empty when absent (tests then GTEST_SKIP).
inline std::filesystem::path shared_data_dir() {
  auto p = source_dir().parent_path() / "shared" / "data";
  return std::filesystem::is_directory(p) ? p : std::filesystem::path{};
}
/// The egotrack command-line program.
inline std::filesystem::path cli() { return EGOTRACK_CLI; }
/// A fresh scratch folder under the build tree for one test.
inline std::filesystem::path scratch(const std::string& name) {
  auto p = binary_dir() / "test-scratch" / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}
/// A file's bytes ("" when it cannot be read).
inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Runs a shell command, returns its exit status (not the raw wait status).
inline int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// What a shell command printed (stdout and stderr together) and its exit status.
struct Output {
  int status = -1;
  std::string text;
};

/// Runs a shell command and captures its output.
inline Output capture(const std::string& command) {
  Output out;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return out;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe)) out.text += buffer;
  const int status = pclose(pipe);
  out.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

}  // namespace egotrack::test
