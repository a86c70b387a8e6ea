#pragma once
// `egotrack track --show`: a window with the overlay of each processed frame. highgui stays
// out of the library (it is headless); the window is the program's.

#include <string>

#include <opencv2/core.hpp>

#include "egotrack/tracker.hpp"
#include "egotrack/video/render.hpp"

namespace egotrack::cli {

/// Throws ConfigError when no display is there to open a window on (DISPLAY and
/// WAYLAND_DISPLAY unset), before any work starts.
void check_display();

/// One window showing the rendered overlay. Keys: space pauses and resumes, q (or Esc, or
/// closing the window) quits.
class LiveView {
 public:
  LiveView(std::string title, const RenderConfig& render);
  ~LiveView();
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;
  /// Shows one frame; false when the user asked to quit.
  bool show(const Frame& frame, const TrackerResult& r, double fps);

 private:
  std::string title_;
  Renderer renderer_;
};

}  // namespace egotrack::cli
