// Every value the validator accepts must be safe to run (issue 18, item 1): each key of
// config_keys() is set to 0, -1, huge, NaN and inf (and each choice), and the result must be
// a clean ConfigError (from validate(), or from the first frame for bounds that depend on the
// frame size) or a clean run of the stage that reads the key -- never a signal, an OpenCV or
// C++ exception, or a run past a time bound. Keys added later are swept too.
//
// Each accepted value runs in a forked child, so a crash or a runaway is reported with its
// key instead of taking the test binary down; the parent never starts a thread (it only
// validates), so forking it is safe.

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "egotrack/config.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/detector.hpp"
#include "egotrack/evaluation/metrics.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/synthetic/scene3d.hpp"
#include "egotrack/tracker.hpp"
#include "test_support.hpp"
#include "egotrack/video/render.hpp"

namespace egotrack {
namespace {

using test::kSanitized;

// A run that takes longer than this on 96x72 frames is a runaway (the defaults take ~0.05 s).
constexpr unsigned kSecondsPerRun = kSanitized ? 120 : 20;
// More memory than this for 96x72 frames is a runaway (the defaults need ~150 MB).
constexpr rlim_t kMemoryPerRun = rlim_t{3} << 30;

bool starts_with(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

/// The values tried for a key of this kind.
std::vector<std::string> values_for(const ConfigKey& key) {
  switch (key.kind) {
    case ValueKind::Integer: return {"0", "-1", "99999", "1000000", "2147483647"};
    case ValueKind::Unsigned: return {"0", "1", "4294967295"};
    case ValueKind::Number: return {"0", "-1", "1e-300", "1e6", "1e12", "1e300", ".nan", ".inf"};
    case ValueKind::Boolean: return {"true", "false"};
    case ValueKind::Choice: return key.choices;
    case ValueKind::IntegerList: return {"[]", "[-1]", "[0, 2147483647]"};
    case ValueKind::Text: return {};
  }
  return {};
}

/// The other keys a key needs to be read at all (an estimator's settings need that estimator).
Config context_for(const std::string& key) {
  Config c;
  c.threads = 1;
  if (starts_with(key, "ego.three_best.")) c.ego.kind = EstimatorKind::ThreeBest;
  if (starts_with(key, "ego.ransac.")) c.ego.kind = EstimatorKind::Ransac;
  if (starts_with(key, "ego.fourier_mellin.")) c.ego.kind = EstimatorKind::FourierMellin;
  if (starts_with(key, "ego.epipolar.")) c.ego.kind = EstimatorKind::Epipolar;
  if (starts_with(key, "render.")) c.render.panels = true;
  return c;
}

SynthSequence small_sequence(int frames) {
  SynthConfig s;
  s.frames = frames;
  s.size = {96, 72};
  s.objects = 1;
  return generate_synthetic(s);
}

void run_mono(const Config& c) {
  const auto seq = small_sequence(4);
  Tracker tracker(c);
  for (const Frame& f : seq.frames) tracker.process(f);
}

void run_detector(const Config& c) {
  const auto seq = small_sequence(4);
  Detector detector(c);
  for (const Frame& f : seq.frames) detector.process(f);
}

void run_stereo(const Config& c) {
  Scene3dConfig s;
  s.frames = 3;
  s.size = {96, 72};
  s.supersample = 1;
  s.stereo = true;
  const auto seq = generate_scene3d(s);
  Sensors sensors;
  sensors.stereo = stereo_calib(seq);
  Tracker tracker(c, sensors);
  for (std::size_t i = 0; i < seq.frames.size(); ++i) tracker.process(seq.frames[i], seq.right[i]);
}

void run_render(const Config& c) {
  const auto seq = small_sequence(3);
  Tracker tracker(c);
  Renderer renderer(c.render);
  for (const Frame& f : seq.frames) {
    const TrackerResult& r = tracker.process(f);
    (void)renderer.render({f, r.evidence, r.particles, r.clusters, r.tracks, 10.0, &r.ego});
  }
}

void run_eval(const Config& c) {
  const auto seq = small_sequence(3);
  EvaluationOptions options;
  static_cast<EvaluationConfig&>(options) = c.eval;
  (void)evaluate(seq.ground_truth, seq.ground_truth, options);
}

/// The stage that reads `key`, run with `c`.
void run_stage(const std::string& key, const Config& c) {
  if (starts_with(key, "stereo.")) return run_stereo(c);
  if (starts_with(key, "render.")) return run_render(c);
  if (starts_with(key, "eval.")) return run_eval(c);
  if (starts_with(key, "detection.")) return run_detector(c);
  run_mono(c);
}

enum ChildExit { kRan = 0, kConfigError = 3, kOtherError = 4 };

/// Runs the stage in a child; "" when it ran or threw ConfigError, else what went wrong.
std::string run_isolated(const std::string& key, const Config& c) {
  int out[2];
  if (pipe(out) != 0) return "pipe failed";
  const pid_t pid = fork();
  if (pid < 0) return "fork failed";
  if (pid == 0) {
    close(out[0]);
    alarm(kSecondsPerRun);
    if (!kSanitized) {
      const rlimit limit{kMemoryPerRun, kMemoryPerRun};
      setrlimit(RLIMIT_AS, &limit);
    }
    int code = kRan;
    std::string what;
    try {
      run_stage(key, c);
    } catch (const ConfigError&) {
      code = kConfigError;
    } catch (const std::exception& e) {
      code = kOtherError;
      what = e.what();
    }
    if (!what.empty()) (void)!write(out[1], what.data(), std::min<std::size_t>(what.size(), 400));
    close(out[1]);
    _exit(code);
  }
  close(out[1]);
  std::string message;
  char buffer[512];
  ssize_t n = 0;
  while ((n = read(out[0], buffer, sizeof buffer)) > 0) message.append(buffer, static_cast<std::size_t>(n));
  close(out[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    return sig == SIGALRM ? "ran longer than " + std::to_string(kSecondsPerRun) + " s"
                          : "killed by signal " + std::to_string(sig);
  }
  if (!WIFEXITED(status)) return "did not exit";
  if (WEXITSTATUS(status) == kRan || WEXITSTATUS(status) == kConfigError) return "";
  if (WEXITSTATUS(status) == kOtherError) return "threw: " + message;
  return "exited with " + std::to_string(WEXITSTATUS(status));
}

/// Sweeps the keys whose index modulo `parts` is `part` (so ctest can run parts in parallel
/// and each stays well under its timeout).
void sweep(int part, int parts) {
  const auto& keys = config_keys();
  ASSERT_GT(keys.size(), 100u);
  int accepted = 0, rejected = 0;
  std::vector<std::string> failures;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (static_cast<int>(i % static_cast<std::size_t>(parts)) != part) continue;
    const ConfigKey& key = keys[i];
    for (const std::string& value : values_for(key)) {
      Config c = context_for(key.key);
      try {
        set_config_value(c, key.key, value);
        validate(c);
      } catch (const ConfigError&) {
        ++rejected;
        continue;
      }
      ++accepted;
      const std::string failure = run_isolated(key.key, c);
      if (!failure.empty()) failures.push_back(key.key + "=" + value + ": " + failure);
    }
  }
  for (const auto& f : failures) ADD_FAILURE() << f;
  EXPECT_GT(accepted, 0);
  EXPECT_GT(rejected, 0);
}

TEST(ConfigSweep, EveryAcceptedValueRunsCleanlyPart0) { sweep(0, 4); }
TEST(ConfigSweep, EveryAcceptedValueRunsCleanlyPart1) { sweep(1, 4); }
TEST(ConfigSweep, EveryAcceptedValueRunsCleanlyPart2) { sweep(2, 4); }
TEST(ConfigSweep, EveryAcceptedValueRunsCleanlyPart3) { sweep(3, 4); }

}  // namespace
}  // namespace egotrack
