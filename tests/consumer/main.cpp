// A consumer of the installed egotrack package: the README's library example, run on the
// bundled sample (its path is the first argument).
#include <egotrack/egotrack.hpp>
#include <iostream>

int main(int argc, char** argv) {
  egotrack::FrameSequence frames(argv[1]);            // folder of images or a video
  egotrack::TrackerConfig config;                      // documented defaults
  config.ego.model = egotrack::WarpModelKind::Affine;  // default Homography; or Bilinear, ...
  egotrack::Tracker tracker(config);                   // validates: ConfigError names the key
  int rows = 0;
  while (auto frame = frames.next()) {
    const auto& result = tracker.process(*frame);
    for (const auto& track : result.confirmed()) {
      std::cout << frame->index << " id " << track.id << " at " << track.box << "\n";
      ++rows;
    }
  }
  return rows > 0 ? 0 : 1;  // the sample has moving objects: some confirmed tracks must appear
}
