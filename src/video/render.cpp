#include "egotrack/video/render.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <stdexcept>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace egotrack {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kHeaderBackground(34, 30, 28);
const cv::Scalar kHeaderText(235, 235, 235);
const cv::Scalar kWarnText(60, 170, 255);      // orange: untrusted evidence, failed ego-motion
const cv::Vec3b kInvalid(78, 58, 46);          // outside the valid region R: dark slate
const cv::Scalar kClusterColor(255, 255, 255);
const cv::Scalar kTentativeColor(170, 170, 170);

int even_up(int v) { return v + (v & 1); }

int cv_colormap(ColorMapKind kind) {
  switch (kind) {
    case ColorMapKind::Turbo: return cv::COLORMAP_TURBO;
    case ColorMapKind::Inferno: return cv::COLORMAP_INFERNO;
    case ColorMapKind::Viridis: return cv::COLORMAP_VIRIDIS;
    case ColorMapKind::Magma: return cv::COLORMAP_MAGMA;
    case ColorMapKind::Plasma: return cv::COLORMAP_PLASMA;
    case ColorMapKind::Jet: return cv::COLORMAP_JET;
    case ColorMapKind::Hot: return cv::COLORMAP_HOT;
    case ColorMapKind::Bone: return cv::COLORMAP_BONE;
  }
  return cv::COLORMAP_TURBO;
}

// 256 colours of an OpenCV colour map, sampled from map index `first` up to `last`. Done once:
// per frame we look colours up ourselves, because cv::applyColorMap converts grey to BGR and
// allocates on every call.
std::vector<cv::Vec3b> make_lut(ColorMapKind kind, int first, int last) {
  cv::Mat ramp(1, 256, CV_8UC1);
  for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(i) = cv::saturate_cast<std::uint8_t>(first + i * (last - first) / 255);
  cv::Mat colors;
  cv::applyColorMap(ramp, colors, cv_colormap(kind));
  std::vector<cv::Vec3b> lut(256);
  for (int i = 0; i < 256; ++i) lut[static_cast<std::size_t>(i)] = colors.at<cv::Vec3b>(i);
  return lut;
}

// Black or white, whichever reads better on `bg`.
cv::Scalar text_on(const cv::Scalar& bg) {
  const double luma = 0.114 * bg[0] + 0.587 * bg[1] + 0.299 * bg[2];
  return luma > 140 ? cv::Scalar(0, 0, 0) : cv::Scalar(255, 255, 255);
}

int text_width(const std::string& s, double font, int thickness) {
  int baseline = 0;
  return cv::getTextSize(s, kFont, font, thickness, &baseline).width;
}

// Shortens `s` with a trailing "..." until it is at most `max_width` pixels wide.
void fit_text(std::string& s, int max_width, double font, int thickness) {
  if (text_width(s, font, thickness) <= max_width) return;
  while (!s.empty()) {
    s.pop_back();
    if (text_width(s + "...", font, thickness) <= max_width) break;
  }
  if (!s.empty()) s += "...";
}

}  // namespace

cv::Scalar track_color(int id) {
  // Hue stepped by the golden ratio: neighbouring ids get far-apart hues, and the colour of an
  // id never depends on which other tracks exist.
  const double h = std::fmod(std::abs(id) * 0.6180339887498949 + 0.11, 1.0) * 6.0;
  const double s = 0.80, v = 1.0;
  const int sector = static_cast<int>(h) % 6;
  const double f = h - std::floor(h);
  const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = v, g = t, b = p;
  switch (sector) {
    case 0: r = v, g = t, b = p; break;
    case 1: r = q, g = v, b = p; break;
    case 2: r = p, g = v, b = t; break;
    case 3: r = p, g = q, b = v; break;
    case 4: r = t, g = p, b = v; break;
    default: r = v, g = p, b = q; break;
  }
  return {std::round(255 * b), std::round(255 * g), std::round(255 * r)};
}

Renderer::Renderer(const RenderConfig& config) : config_(config) {
  validate(config_);
  // The particle map skips both ends of the colour map: the darkest eighth, so that even the
  // lightest particles stay visible on the dimmed frame, and the last eighth, which for turbo
  // is a dark red that reads as "dim" although it means "heaviest".
  particle_lut_ = make_lut(config_.particle_colormap, 32, 224);
  diff_lut_ = make_lut(config_.diff_colormap, 0, 255);
  const int r = config_.particle_radius;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      if (dx * dx + dy * dy <= r * r + r) disc_.emplace_back(dx, dy);
    }
  }
  counts_.resize(256);
}

RenderLayout Renderer::layout(cv::Size frame) const {
  if (frame.width <= 0 || frame.height <= 0) {
    throw std::invalid_argument(fmt::format("Renderer: empty frame size {}x{}", frame.width, frame.height));
  }
  RenderLayout L;
  if (config_.scale > 0) {
    L.scale = config_.scale;
  } else if (frame.width < config_.upscale_below) {
    L.scale = 2.0;
  } else {
    L.scale = 1.0;
    while (config_.downscale_above > 0 && frame.width * L.scale > config_.downscale_above) L.scale *= 0.5;
  }
  L.panel = {std::max(2, even_up(static_cast<int>(std::lround(frame.width * L.scale)))),
             std::max(2, even_up(static_cast<int>(std::lround(frame.height * L.scale))))};
  L.panels = config_.panels ? 3 : 1;
  // Text grows with the panel so it keeps its share of the picture on large frames.
  L.font = config_.font_scale * std::max(1.0, L.panel.width / 640.0);
  L.thickness = L.font >= 0.9 ? 2 : 1;
  int baseline = 0;
  const cv::Size text = cv::getTextSize("Ag", kFont, L.font, L.thickness, &baseline);
  const int pad = std::max(3, static_cast<int>(std::lround(L.font * 10)));
  L.line_height = even_up(text.height + baseline + pad);
  L.header_height = 2 * L.line_height;
  L.output = {L.panel.width * L.panels, L.header_height + L.panel.height};
  return L;
}

cv::Point2d Renderer::to_output(cv::Point2d p, cv::Size frame, int panel_index) const {
  const RenderLayout L = layout(frame);
  const double sx = double(L.panel.width) / frame.width, sy = double(L.panel.height) / frame.height;
  return {(p.x + 0.5) * sx - 0.5 + panel_index * L.panel.width, (p.y + 0.5) * sy - 0.5 + L.header_height};
}

cv::Vec3b Renderer::weight_color(double level) const {
  const int i = static_cast<int>(std::lround(std::clamp(level, 0.0, 1.0) * 255));
  return particle_lut_[static_cast<std::size_t>(i)];
}

cv::Point2d Renderer::map(cv::Point2d p) const {
  const double sx = double(layout_.panel.width) / frame_size_.width;
  const double sy = double(layout_.panel.height) / frame_size_.height;
  return {(p.x + 0.5) * sx - 0.5, (p.y + 0.5) * sy - 0.5};
}

void Renderer::ensure_layout(cv::Size frame) {
  if (frame == frame_size_ && !canvas_.empty()) return;
  frame_size_ = frame;
  layout_ = layout(frame);
  canvas_.create(layout_.output, CV_8UC3);
  scratch_.create(frame, CV_8UC3);
}

const cv::Mat& Renderer::render(const RenderInput& in) {
  const Frame& frame = in.frame;
  if (frame.empty() && frame.color.empty()) throw std::invalid_argument("Renderer::render: empty frame");
  if (!frame.color.empty() && frame.color.type() != CV_8UC3) {
    throw std::invalid_argument(fmt::format("Renderer::render: frame {} color must be CV_8UC3", frame.index));
  }
  if (frame.color.empty() && frame.gray.type() != CV_8UC1) {
    throw std::invalid_argument(fmt::format("Renderer::render: frame {} gray must be CV_8UC1", frame.index));
  }
  const cv::Size size = frame.color.empty() ? frame.gray.size() : frame.color.size();
  if (in.evidence && !in.evidence->diff.empty() && in.evidence->diff.size() != size) {
    throw std::invalid_argument(fmt::format("Renderer::render: evidence of frame {} is {}x{}, the frame {}x{}",
                                            in.evidence->frame, in.evidence->diff.cols, in.evidence->diff.rows,
                                            size.width, size.height));
  }
  ensure_layout(size);
  const RenderLayout& L = layout_;
  canvas_(cv::Rect(0, 0, L.output.width, L.header_height)).setTo(kHeaderBackground);

  auto panel_roi = [&](int i) { return canvas_(cv::Rect(i * L.panel.width, L.header_height, L.panel.width, L.panel.height)); };
  if (L.panels == 3) {
    cv::Mat raw = panel_roi(0), comp = panel_roi(1);
    const MotionEvidence* ev = in.evidence;
    if (ev && !ev->raw_diff.empty()) draw_diff_panel(ev->raw_diff, cv::Mat(), raw);
    else raw.setTo(cv::Scalar::all(0));
    if (ev && !ev->diff.empty()) {
      draw_diff_panel(ev->diff, ev->valid, comp);
      // Confirmed boxes, thin and unlabelled, so one can see what evidence a track sits on.
      for (const Track& t : in.tracks) {
        if (t.state != TrackState::Confirmed) continue;
        const cv::Point2d a = map(t.box.tl()), b = map(t.box.br());
        cv::rectangle(comp, cv::Point(cvRound(a.x), cvRound(a.y)), cv::Point(cvRound(b.x), cvRound(b.y)),
                      track_color(t.id), 1, cv::LINE_8);
      }
    } else {
      comp.setTo(cv::Scalar::all(0));
    }
  }
  cv::Mat overlay = panel_roi(L.panels - 1);
  draw_frame_panel(frame, overlay);
  draw_particles(in.particles, overlay);
  if (config_.draw_clusters) draw_clusters(in.clusters, overlay);
  draw_tracks(in.tracks, overlay);
  // Thin separators between panels, in the header's colour, so two dark difference images
  // do not run into each other.
  for (int i = 1; i < L.panels; ++i) {
    canvas_(cv::Rect(i * L.panel.width, L.line_height, 2, L.output.height - L.line_height)).setTo(kHeaderBackground);
  }
  draw_header(in);
  return canvas_;
}

void Renderer::draw_frame_panel(const Frame& frame, cv::Mat& panel) {
  const cv::Mat* src = &frame.color;
  if (frame.color.empty()) {
    cv::cvtColor(frame.gray, scratch_, cv::COLOR_GRAY2BGR);
    src = &scratch_;
  }
  if (src->size() == panel.size()) {
    src->convertTo(panel, CV_8U, config_.frame_brightness);
  } else {
    cv::resize(*src, panel, panel.size(), 0, 0, panel.cols < src->cols ? cv::INTER_AREA : cv::INTER_LINEAR);
    panel.convertTo(panel, CV_8U, config_.frame_brightness);
  }
}

void Renderer::draw_diff_panel(const cv::Mat& diff, const cv::Mat& valid, cv::Mat& panel) {
  CV_Assert(diff.type() == CV_32FC1);
  const bool has_valid = !valid.empty() && valid.size() == diff.size() && valid.type() == CV_8UC1;
  cv::Mat& target = diff.size() == panel.size() ? panel : scratch_;
  const float gain = static_cast<float>(255.0 / config_.diff_display_max);
  for (int y = 0; y < diff.rows; ++y) {
    const float* d = diff.ptr<float>(y);
    const std::uint8_t* v = has_valid ? valid.ptr<std::uint8_t>(y) : nullptr;
    auto* out = target.ptr<cv::Vec3b>(y);
    for (int x = 0; x < diff.cols; ++x) {
      if (v && v[x] == 0) {
        out[x] = kInvalid;
        continue;
      }
      const float s = std::clamp(d[x] * gain, 0.0f, 255.0f);
      out[x] = diff_lut_[static_cast<std::size_t>(static_cast<int>(s + 0.5f))];
    }
  }
  // Nearest neighbour keeps difference pixels crisp when upscaled; area averaging keeps small
  // blobs visible when shrunk.
  if (&target != &panel) {
    cv::resize(target, panel, panel.size(), 0, 0, panel.cols < target.cols ? cv::INTER_AREA : cv::INTER_NEAREST);
  }
}

void Renderer::draw_particles(std::span<const Particle> particles, cv::Mat& panel) {
  const std::size_t n = particles.size();
  if (n == 0 || config_.max_particles == 0) return;
  const std::size_t max_drawn = static_cast<std::size_t>(config_.max_particles);
  const std::size_t stride = (n + max_drawn - 1) / max_drawn;  // even subsample beyond max_drawn

  float w_max = 0.0f;
  for (std::size_t i = 0; i < n; i += stride) w_max = std::max(w_max, particles[i].weight);
  // Level = position of the weight on a log scale spanning weight_decades below the maximum.
  const double inv_decades = 1.0 / config_.weight_decades;
  levels_.resize(n);
  std::fill(counts_.begin(), counts_.end(), 0);
  std::size_t drawn = 0;
  for (std::size_t i = 0; i < n; i += stride, ++drawn) {
    const float w = particles[i].weight;
    double level = 0.0;
    if (w_max > 0.0f && w > 0.0f) level = 1.0 + std::log10(double(w) / w_max) * inv_decades;
    const int l = static_cast<int>(std::lround(std::clamp(level, 0.0, 1.0) * 255));
    levels_[i] = static_cast<std::uint8_t>(l);
    ++counts_[static_cast<std::size_t>(l)];
  }
  // Counting sort by level, so heavier particles are drawn over lighter ones: O(n), no sort.
  int start = 0;
  for (int& c : counts_) {
    const int k = c;
    c = start;
    start += k;
  }
  order_.resize(drawn);
  for (std::size_t i = 0; i < n; i += stride) order_[static_cast<std::size_t>(counts_[levels_[i]]++)] = static_cast<int>(i);

  // Stamping a precomputed disc: about half the cost of a filled cv::circle per particle
  // (bench_render: 5000 dots with levels and ordering 0.26 ms CPU, cv::circle alone 0.43 ms).
  const int r = config_.particle_radius;
  const int w = panel.cols, h = panel.rows;
  for (const int idx : order_) {
    const Particle& p = particles[static_cast<std::size_t>(idx)];
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
    const cv::Point2d q = map({p.x, p.y});
    const int cx = cvRound(q.x), cy = cvRound(q.y);
    if (cx < -r || cy < -r || cx >= w + r || cy >= h + r) continue;
    const cv::Vec3b color = particle_lut_[levels_[static_cast<std::size_t>(idx)]];
    if (cx >= r && cy >= r && cx < w - r && cy < h - r) {
      for (const cv::Point& o : disc_) panel.ptr<cv::Vec3b>(cy + o.y)[cx + o.x] = color;
    } else {
      for (const cv::Point& o : disc_) {
        const int x = cx + o.x, y = cy + o.y;
        if (x >= 0 && y >= 0 && x < w && y < h) panel.ptr<cv::Vec3b>(y)[x] = color;
      }
    }
  }
}

void Renderer::draw_clusters(std::span<const Cluster> clusters, cv::Mat& panel) {
  const double s = double(layout_.panel.width) / frame_size_.width;
  for (const Cluster& c : clusters) {
    const double a = c.covariance(0, 0), b = c.covariance(0, 1), d = c.covariance(1, 1);
    if (!std::isfinite(a) || !std::isfinite(b) || !std::isfinite(d) || !std::isfinite(c.mean.x) || !std::isfinite(c.mean.y)) continue;
    // Eigen decomposition of the symmetric 2x2 covariance in closed form.
    const double mid = 0.5 * (a + d), rad = std::hypot(0.5 * (a - d), b);
    const double l1 = std::max(0.0, mid + rad), l2 = std::max(0.0, mid - rad);
    const double angle = 0.5 * std::atan2(2 * b, a - d) * 180.0 / CV_PI;
    // 2-sigma ellipse, at least a few output pixels so a tight cluster still shows.
    const double ax1 = std::max(3.0, 2.0 * std::sqrt(l1) * s), ax2 = std::max(3.0, 2.0 * std::sqrt(l2) * s);
    const cv::Point2d m = map(c.mean);
    // Sub-pixel (shift = 4) so small ellipses are round, not octagons.
    constexpr int shift = 4;
    constexpr double k = 1 << shift;
    const cv::Point centre(cvRound(m.x * k), cvRound(m.y * k));
    const cv::Size axes(cvRound(ax1 * k), cvRound(ax2 * k));
    cv::ellipse(panel, centre, axes, angle, 0, 360, kClusterColor, 1, cv::LINE_AA, shift);
    cv::drawMarker(panel, cv::Point(cvRound(m.x), cvRound(m.y)), kClusterColor, cv::MARKER_CROSS, 7, 1, cv::LINE_8);
  }
}

void Renderer::draw_tracks(std::span<const Track> tracks, cv::Mat& panel) {
  const RenderLayout& L = layout_;
  const int box_thickness = std::max(2, static_cast<int>(std::lround(L.font * 4)));
  auto visible = [&](const Track& t) {
    return t.state == TrackState::Confirmed || (t.state == TrackState::Tentative && config_.draw_tentative);
  };
  auto corners = [&](const Track& t) {
    const cv::Point2d a = map(t.box.tl()), b = map(t.box.br());
    return std::pair{cv::Point(cvRound(a.x), cvRound(a.y)), cv::Point(cvRound(b.x), cvRound(b.y))};
  };
  // Pass 1: trails and boxes; pass 2: labels, so that no box is drawn over a label.
  for (const Track& t : tracks) {
    if (!visible(t)) continue;
    const auto [p0, p1] = corners(t);
    if (t.state == TrackState::Tentative) {
      cv::rectangle(panel, p0, p1, kTentativeColor, 1, cv::LINE_8);
      continue;
    }
    const cv::Scalar color = track_color(t.id);
    if (config_.trail_length > 0 && t.trail.size() > 1) {
      const std::size_t keep = std::min(t.trail.size(), static_cast<std::size_t>(config_.trail_length));
      trail_.clear();
      for (std::size_t i = t.trail.size() - keep; i < t.trail.size(); ++i) {
        const cv::Point2d q = map(t.trail[i]);
        trail_.emplace_back(cvRound(q.x), cvRound(q.y));
      }
      for (std::size_t i = 1; i < trail_.size(); ++i) {
        // Older segments thinner, so the direction of travel reads at a glance.
        const int th = i * 2 >= trail_.size() ? box_thickness : 1;
        cv::line(panel, trail_[i - 1], trail_[i], color, th, cv::LINE_AA);
      }
    }
    cv::rectangle(panel, p0, p1, color, box_thickness, cv::LINE_8);
  }

  // Id labels: filled in the track's colour. Placed greedily at the first of a few spots
  // around the box that lies inside the panel and overlaps no label placed before (above
  // left, above right, below left, below right, inside top left), else where it overlaps least.
  const double font = L.font * 1.15;
  const int thickness = std::max(2, static_cast<int>(std::lround(font * 2.6)));  // bold: ids must read at a glance
  placed_.clear();
  for (const Track& t : tracks) {
    if (t.state != TrackState::Confirmed) continue;
    const auto [p0, p1] = corners(t);
    const cv::Scalar color = track_color(t.id);
    text_ = fmt::format("{}", t.id);
    int baseline = 0;
    const cv::Size ts = cv::getTextSize(text_, kFont, font, thickness, &baseline);
    const int pad = std::max(3, static_cast<int>(std::lround(font * 6)));
    const int lw = ts.width + 2 * pad, lh = ts.height + 2 * pad;
    const int half = box_thickness / 2;
    const int left = std::min(p0.x, p1.x) - half, right = std::max(p0.x, p1.x) + half + 1;
    const int top = std::min(p0.y, p1.y) - half, bottom = std::max(p0.y, p1.y) + half + 1;
    const cv::Point candidates[] = {{left, top - lh}, {right - lw, top - lh}, {left, bottom},
                                    {right - lw, bottom}, {left + box_thickness, top + box_thickness}};
    cv::Rect best;
    int best_overlap = -1;
    for (const cv::Point& c : candidates) {
      const cv::Rect r(std::clamp(c.x, 0, std::max(0, panel.cols - lw)), std::clamp(c.y, 0, std::max(0, panel.rows - lh)), lw, lh);
      // A spot that had to be pushed inside the panel counts as a full overlap: it would cover the box.
      int overlap = r.tl() == c ? 0 : lw * lh;
      for (const cv::Rect& q : placed_) overlap += (r & q).area();
      if (best_overlap < 0 || overlap < best_overlap) {
        best = r;
        best_overlap = overlap;
      }
      if (overlap == 0) break;
    }
    placed_.push_back(best);
    cv::rectangle(panel, best, color, cv::FILLED);
    cv::putText(panel, text_, cv::Point(best.x + pad, best.y + pad + ts.height), kFont, font, text_on(color), thickness,
                cv::LINE_AA);
  }
}

int Renderer::draw_legend(cv::Point right_top, int left_limit, const std::vector<cv::Vec3b>& lut, const char* low,
                          const char* high) {
  const RenderLayout& L = layout_;
  int baseline = 0;
  const cv::Size th = cv::getTextSize("Ag", kFont, L.font, L.thickness, &baseline);
  const int gap = std::max(4, th.height / 2);
  const int bar_w = std::max(48, th.height * 7), bar_h = th.height + 2;
  const int high_w = text_width(high, L.font, L.thickness), low_w = text_width(low, L.font, L.thickness);
  const int x_high = right_top.x - gap - high_w;
  const int x_bar = x_high - gap - bar_w;
  const int x_low = x_bar - gap - low_w;
  if (x_low < left_limit || right_top.x > canvas_.cols) return right_top.x;  // no room (tiny frames): no legend
  const int baseline_y = right_top.y + (L.line_height + th.height) / 2;
  const int bar_y = baseline_y - th.height - 1;
  cv::putText(canvas_, low, {x_low, baseline_y}, kFont, L.font, kHeaderText, L.thickness, cv::LINE_AA);
  cv::putText(canvas_, high, {x_high, baseline_y}, kFont, L.font, kHeaderText, L.thickness, cv::LINE_AA);
  for (int x = 0; x < bar_w; ++x) {
    const cv::Vec3b c = lut[static_cast<std::size_t>(x * 255 / (bar_w - 1))];
    for (int y = 0; y < bar_h; ++y) canvas_.ptr<cv::Vec3b>(bar_y + y)[x_bar + x] = c;
  }
  return x_low;
}

void Renderer::draw_header(const RenderInput& in) {
  const RenderLayout& L = layout_;
  int baseline = 0;
  const cv::Size th = cv::getTextSize("Ag", kFont, L.font, L.thickness, &baseline);
  const int pad = std::max(6, th.height / 2);
  auto text_y = [&](int line) { return line * L.line_height + (L.line_height + th.height) / 2; };

  int confirmed = 0, tentative = 0;
  for (const Track& t : in.tracks) {
    confirmed += t.state == TrackState::Confirmed;
    tentative += t.state == TrackState::Tentative;
  }
  text_.clear();
  auto out = std::back_inserter(text_);
  auto plural = [](std::size_t n) { return n == 1 ? "" : "s"; };
  fmt::format_to(out, "frame {}  |  {} particle{}  |  {} cluster{}  |  {} track{}", in.frame.index, in.particles.size(),
                 plural(in.particles.size()), in.clusters.size(), plural(in.clusters.size()), confirmed,
                 plural(static_cast<std::size_t>(confirmed)));
  if (tentative > 0 && config_.draw_tentative) fmt::format_to(out, " (+{} tentative)", tentative);
  if (in.fps > 0) fmt::format_to(out, "  |  {:.1f} frames/s", in.fps);
  cv::putText(canvas_, text_, {pad, text_y(0)}, kFont, L.font, kHeaderText, L.thickness, cv::LINE_AA);

  // The ego-motion summary: in the first line beside the counts when panels make it wide,
  // else on the second line.
  std::string ego;
  cv::Scalar ego_color = kHeaderText;
  if (in.ego) {
    if (in.ego->ok) {
      ego = fmt::format("{}: {}/{} inliers, rms {:.2f} px", in.ego->estimator.empty() ? "ego-motion" : in.ego->estimator,
                        in.ego->inliers, in.ego->matches, in.ego->rms);
    } else {
      ego = fmt::format("ego-motion failed: {}", in.ego->message.empty() ? "no estimate" : in.ego->message);
      ego_color = kWarnText;
    }
  }
  const int status_right = pad + text_width(text_, L.font, L.thickness);
  if (L.panels == 3) {
    if (!ego.empty()) {
      fit_text(ego, L.output.width - status_right - 4 * pad, L.font, L.thickness);
      const int w = text_width(ego, L.font, L.thickness);
      cv::putText(canvas_, ego, {L.output.width - pad - w, text_y(0)}, kFont, L.font, ego_color, L.thickness, cv::LINE_AA);
    }
    const bool untrusted = in.evidence && !in.evidence->trusted;
    const std::string max_label = fmt::format("{:g}+", config_.diff_display_max);
    for (int i = 0; i < 3; ++i) {
      const int x = i * L.panel.width;
      const cv::Point right_top(x + L.panel.width - 3 * pad, L.line_height);  // clear of the next label
      const int legend_left = i < 2 ? draw_legend(right_top, x, diff_lut_, "0", max_label.c_str())
                                    : draw_legend(right_top, x, particle_lut_, "weight: low", "high");
      // The middle panel names the evidence when its model says how it was made (auto, the
      // epipolar evidence's fallbacks).
      const std::string evidence_name =
          in.evidence && !in.evidence->model.empty() ? in.evidence->model : std::string("compensated difference");
      std::string label = i == 0 ? "uncompensated difference"
                          : i == 1 ? (untrusted ? evidence_name + " (untrusted)" : evidence_name)
                                   : "particles";
      fit_text(label, legend_left - x - 3 * pad, L.font, L.thickness);
      cv::putText(canvas_, label, {x + pad, text_y(1)}, kFont, L.font, (i == 1 && untrusted) ? kWarnText : kHeaderText,
                  L.thickness, cv::LINE_AA);
    }
  } else {
    const int legend_left = draw_legend({L.output.width - pad, L.line_height}, 0, particle_lut_, "particle weight: low", "high");
    if (!ego.empty()) {
      fit_text(ego, legend_left - 3 * pad, L.font, L.thickness);
      cv::putText(canvas_, ego, {pad, text_y(1)}, kFont, L.font, ego_color, L.thickness, cv::LINE_AA);
    }
  }
}

}  // namespace egotrack
