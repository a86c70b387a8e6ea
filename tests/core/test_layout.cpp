// The layout keeps the architecture of docs/architecture.md: stages do not include the root
// configuration or the pipeline, apps/ never builds a stage itself, no public header pulls in a
// private dependency, and every public header is in a stage folder or one of the few top-level
// ones. Reads the source tree (EGOTRACK_SOURCE_DIR).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Files below `dir` (recursively) with one of the extensions.
std::vector<fs::path> files(const fs::path& dir, const std::set<std::string>& extensions) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file() && extensions.count(e.path().extension().string())) out.push_back(e.path());
  }
  return out;
}

const fs::path kInclude = egotrack::test::source_dir() / "include" / "egotrack";

}  // namespace

TEST(Layout, StagesIncludeNeitherTheRootConfigNorThePipeline) {
  // evaluation/ runs whole pipelines (the report, the benchmark), so it may include tracker.hpp.
  const std::regex root(R"(#include\s+"egotrack/config\.hpp")"), pipeline(R"(#include\s+"egotrack/(tracker|detector)\.hpp")");
  int checked = 0;
  for (const auto& p : files(kInclude, {".hpp"})) {
    const fs::path rel = fs::relative(p, kInclude);
    if (rel.parent_path().empty()) continue;  // the top level wires the stages
    const std::string text = read(p);
    ++checked;
    EXPECT_FALSE(std::regex_search(text, root)) << rel << " includes the root configuration";
    if (rel.begin()->string() != "evaluation") {
      EXPECT_FALSE(std::regex_search(text, pipeline)) << rel << " includes the pipeline";
    }
  }
  EXPECT_GT(checked, 30);
}

TEST(Layout, AppsNeverBuildAStage) {
  // The library wires estimators, evidence models and the stereo path (Tracker, Detector).
  const std::regex wiring(
      R"(\bmake_[a-z_]*estimator\s*\(|\bmake_evidence_model\s*\(|\bCompensator\b|\bStereoPipeline\s+\w|\bThresholdDetector\b|\bmake_default_filter\s*\()");
  const auto sources = files(egotrack::test::source_dir() / "apps", {".cpp", ".hpp"});
  ASSERT_FALSE(sources.empty());
  for (const auto& p : sources) EXPECT_FALSE(std::regex_search(read(p), wiring)) << p << " builds a stage";
}

TEST(Layout, PublicHeadersUseNoPrivateDependency) {
  const std::regex private_dep(R"(#include\s+[<"](fmt|yaml-cpp|spdlog|nlohmann|CLI)/)");
  for (const auto& p : files(kInclude, {".hpp"})) {
    const std::string text = read(p);
    EXPECT_FALSE(std::regex_search(text, private_dep)) << p;
    EXPECT_EQ(text.find("namespace detail"), std::string::npos) << p << " exposes a detail namespace";
  }
}

TEST(Layout, PublicHeadersAreInStageFolders) {
  std::set<std::string> stages, top;
  for (const auto& e : fs::directory_iterator(kInclude)) {
    (e.is_directory() ? stages : top).insert(e.path().filename().string());
  }
  EXPECT_GE(stages.size(), 5u);
  EXPECT_EQ(top, (std::set<std::string>{"config.hpp", "detector.hpp", "egotrack.hpp", "tracker.hpp"}));
  // Each stage has its sources beside it.
  for (const auto& s : stages) EXPECT_TRUE(fs::is_directory(egotrack::test::source_dir() / "src" / s)) << s;
}
