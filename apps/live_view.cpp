#include "live_view.hpp"

#include <cstdlib>

#include <opencv2/highgui.hpp>

#include "egotrack/core/error.hpp"

namespace egotrack::cli {

void check_display() {
  const char* x11 = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if ((x11 == nullptr || *x11 == '\0') && (wayland == nullptr || *wayland == '\0'))
    throw ConfigError("--show needs a display (DISPLAY is not set); the outputs are written without it");
}

LiveView::LiveView(std::string title, const RenderConfig& render) : title_(std::move(title)), renderer_(render) {
  cv::namedWindow(title_, cv::WINDOW_AUTOSIZE);
}

LiveView::~LiveView() { cv::destroyWindow(title_); }

bool LiveView::show(const Frame& frame, const TrackerResult& r, double fps) {
  RenderInput in{frame};
  in.evidence = r.evidence;
  in.particles = r.particles;
  in.clusters = r.clusters;
  in.tracks = r.tracks;
  in.fps = fps;
  in.ego = r.first ? nullptr : &r.ego;
  cv::imshow(title_, renderer_.render(in));
  for (bool paused = false;;) {
    const int key = cv::waitKey(paused ? 100 : 1) & 0xff;
    if (key == 'q' || key == 27) return false;
    if (cv::getWindowProperty(title_, cv::WND_PROP_VISIBLE) < 1) return false;  // closed
    if (key == ' ') paused = !paused;
    if (!paused) return true;
  }
}

}  // namespace egotrack::cli
