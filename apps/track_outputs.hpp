#pragma once
// What `egotrack track` writes for one sequence: the ego-motion CSV, the tracks (MOTChallenge
// and JSON lines), the stereo path's own files, the overlay video or PNG frames, and the
// per-stage timing for summary.json. The pipeline itself is the library's Tracker.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "egotrack/io/ego_csv.hpp"
#include "egotrack/io/mot.hpp"
#include "egotrack/io/atomic_file.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/particles_csv.hpp"
#include "egotrack/tracker.hpp"
#include "egotrack/video/render.hpp"
#include "egotrack/video/video_writer.hpp"

namespace egotrack::cli {

/// Where one sequence's outputs go; empty paths are not written.
struct OutputPlan {
  std::filesystem::path dir;  ///< Empty when only explicit files are written.
  std::filesystem::path ego, tracks, jsonl, video, frames_dir, summary;
  std::filesystem::path stereo_boxes, stereo_motion;  ///< Stereo path only.
  std::filesystem::path particles;  ///< --particles-out: every frame's particles (io/particles_csv.hpp).
};

/// A file or folder the run reads, for check_output_plan: "INPUT", "--right", "--imu", ...
struct NamedInput {
  std::string what;
  std::filesystem::path path;
};

/// An output file and the option that names it ("tracks (--tracks)"), for check_output_paths.
struct NamedOutput {
  std::string what;
  std::filesystem::path path;  ///< Empty: not written, not checked.
};

/// Refuses, before anything is written, outputs that clash: two on one path, a file output
/// that is an existing folder, an output that is one of the inputs, or a `frames_dir` (may be
/// empty) that is an input folder or one of the files. Throws ConfigError naming both. Every
/// command that writes files calls it (track through check_output_plan, detect directly).
void check_output_paths(const std::vector<NamedOutput>& files, const std::filesystem::path& frames_dir,
                        const std::vector<NamedInput>& inputs);

/// Refuses, before anything is written, a plan whose outputs clash: two outputs on one path
/// (`--ego o/x.txt --tracks o/x.txt`, `--json o/summary.json`), a file output that is an
/// existing folder, an output that is one of the inputs, or a --frames-dir that is an input
/// folder (its frames would be overwritten). Throws ConfigError naming both.
void check_output_plan(const OutputPlan& plan, const std::vector<NamedInput>& inputs);

/// An exclusive flock(2) on "<folder>/.egotrack.lock" of every folder the plan writes to,
/// held for the run, so a second run on the same output folder fails at once instead of
/// mixing its rows into the first one's files. Released when destroyed (or the process ends).
class OutputLock {
 public:
  /// Creates the folders. Throws InputError naming the folder when another run holds it.
  explicit OutputLock(const OutputPlan& plan);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  std::vector<int> fds_;
};

/// Running means of the per-stage times (and of the stereo stages, when they run).
class StageStats {
 public:
  void add(const TrackerResult& r);
  [[nodiscard]] nlohmann::json to_json() const;

 private:
  StageTimes sum_;
  StereoTimes stereo_;
  bool with_stereo_ = false;
  int frames_ = 0;
};

/// Opens every output of `plan` and writes each processed frame to them, flushing per frame
/// so that an interrupted run keeps every frame it finished.
class TrackOutputs {
 public:
  /// `fps` is the video's frame rate. Throws InputError naming a file that cannot be created.
  TrackOutputs(const OutputPlan& plan, const RenderConfig& render, double fps);
  ~TrackOutputs();

  /// Writes one processed frame (`r` is the tracker's result for `frame`). `to_input` carries
  /// the processed frame's pixels to the input's (--resize); `fps_now` is shown in the video.
  void write(const Frame& frame, const TrackerResult& r, cv::Point2d to_input, double fps_now);
  /// With `complete`: finishes every file and checks it (the video must play back), then
  /// renames them all into place; a failure leaves the part files and no final name replaced.
  /// Without (an interrupted run): keeps every file under its part name ("tracks.txt.part",
  /// "overlay.part.mp4"), never replacing a complete earlier output. Says which were written.
  [[nodiscard]] nlohmann::json close(bool complete = true);
  /// The distinct ids of the confirmed tracks written so far.
  [[nodiscard]] std::size_t confirmed_tracks() const { return confirmed_ids_.size(); }

 private:
  OutputPlan plan_;
  double fps_;
  std::optional<EgoCsvWriter> ego_;
  std::optional<MotWriter> tracks_;
  std::optional<AtomicFile> jsonl_;
  std::optional<MotWriter> stereo_boxes_;
  std::optional<AtomicFile> stereo_motion_;
  std::optional<ParticleCsvWriter> particles_;  ///< Opened at the first frame, which gives the size.
  std::optional<Renderer> renderer_;
  std::unique_ptr<VideoSink> video_;
  std::unique_ptr<PngSink> pngs_;
  std::vector<int> confirmed_ids_;
};

}  // namespace egotrack::cli
