#include "egotrack/evaluation/benchmark.hpp"

#include "egotrack/core/timing.hpp"
#include "egotrack/evaluation/metrics.hpp"
#include "egotrack/registration/features.hpp"
#include "egotrack/registration/ransac.hpp"
#include "egotrack/registration/two_pass.hpp"

namespace egotrack {
PipelineTiming time_pipeline(const std::vector<Frame>& frames, const TrackerConfig& config, int repeat) {
  Tracker tracker(config);
  PipelineTiming out;
  StageTimes sum;
  double wall_ms = 0.0;
  std::size_t particles = 0;
  for (int pass = 0; pass < repeat; ++pass) {
    tracker.reset();
    for (const Frame& f : frames) {
      const auto t0 = Clock::now();
      const TrackerResult& r = tracker.process(f);
      const auto t1 = Clock::now();
      if (pass == 0 || r.first) continue;
      wall_ms += ms_between(t0, t1);
      sum.ego += r.times.ego;
      sum.compensation += r.times.compensation;
      sum.filter += r.times.filter;
      sum.clusters += r.times.clusters;
      sum.tracks += r.times.tracks;
      particles += r.particles.size();
      ++out.frames_timed;
    }
  }
  const double n = out.frames_timed > 0 ? out.frames_timed : 1;
  out.mean = {sum.ego / n, sum.compensation / n, sum.filter / n, sum.clusters / n, sum.tracks / n};
  out.end_to_end_ms = wall_ms / n;
  out.mean_particles = static_cast<double>(particles) / n;
  return out;
}

FitComparison compare_fits(const std::vector<Frame>& frames, const EstimatorConfig& config, int repeat,
                           const std::vector<Warp>& truth) {
  FitComparison out;
  if (frames.empty()) return out;
  const cv::Size size = frames.front().size();
  CorrespondenceFinder finder(config.features);
  TwoPassScratch two_pass_scratch;
  RansacScratch ransac_scratch;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const Correspondences corr = finder.find(frames[i - 1], frames[i]);
    EgoMotion tp, rs;
    for (int r = 0; r < repeat; ++r) {
      auto time_two_pass = [&] {
        const auto t0 = Clock::now();
        tp = fit_two_pass(corr, config.model, config.two_pass, size, two_pass_scratch);
        out.two_pass_ms.push_back(ms_between(t0, Clock::now()));
      };
      auto time_ransac = [&] {
        const auto t0 = Clock::now();
        rs = fit_ransac(corr, config.model, config.ransac, size, ransac_scratch);
        out.ransac_ms.push_back(ms_between(t0, Clock::now()));
      };
      if (r % 2 == 0) {
        time_two_pass(), time_ransac();
      } else {
        time_ransac(), time_two_pass();
      }
    }
    if (i - 1 < truth.size()) {
      if (tp.ok) out.two_pass_error.push_back(mean_grid_error(tp.warp, truth[i - 1], size));
      if (rs.ok) out.ransac_error.push_back(mean_grid_error(rs.warp, truth[i - 1], size));
    }
  }
  return out;
}

}  // namespace egotrack
