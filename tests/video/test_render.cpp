#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/config.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/video/render.hpp"
#include "render_fixture.hpp"
#include "test_support.hpp"

using namespace egotrack;

namespace {

Frame plain_frame(cv::Size size, cv::Scalar color = {120, 120, 120}) {
  Frame f;
  f.index = 5;
  f.color = cv::Mat(size, CV_8UC3, color);
  cv::cvtColor(f.color, f.gray, cv::COLOR_BGR2GRAY);
  return f;
}

cv::Vec3b at(const cv::Mat& img, cv::Point2d p) { return img.at<cv::Vec3b>(cvRound(p.y), cvRound(p.x)); }

int color_distance(cv::Vec3b a, cv::Vec3b b) {
  return std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]);
}

cv::Vec3b to_vec(cv::Scalar s) {
  return {cv::saturate_cast<uchar>(s[0]), cv::saturate_cast<uchar>(s[1]), cv::saturate_cast<uchar>(s[2])};
}

// Pixels of `img` inside `r` equal to `c`.
int count_color(const cv::Mat& img, cv::Rect r, cv::Vec3b c) {
  r &= cv::Rect(0, 0, img.cols, img.rows);
  int n = 0;
  for (int y = r.y; y < r.br().y; ++y)
    for (int x = r.x; x < r.br().x; ++x) n += img.at<cv::Vec3b>(y, x) == c;
  return n;
}

// Pixels that look like label text: near white or near black (neither a track colour, whose
// channels span [51, 255], nor the dimmed grey test frames).
int count_text(const cv::Mat& img, cv::Rect r) {
  r &= cv::Rect(0, 0, img.cols, img.rows);
  int n = 0;
  for (int y = r.y; y < r.br().y; ++y)
    for (int x = r.x; x < r.br().x; ++x) {
      const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
      n += (c[0] > 215 && c[1] > 215 && c[2] > 215) || (c[0] < 30 && c[1] < 30 && c[2] < 30);
    }
  return n;
}

Track confirmed_track(int id, cv::Rect2d box) {
  Track t;
  t.id = id;
  t.state = TrackState::Confirmed;
  t.box = box;
  t.centre = (box.tl() + box.br()) * 0.5;
  return t;
}

}  // namespace

TEST(Render, LayoutIsDeterministicAndUpscalesSmallFrames) {
  RenderConfig cfg;
  Renderer single(cfg);
  const RenderLayout small = single.layout({320, 240});
  EXPECT_EQ(small.scale, 2);
  EXPECT_EQ(small.panel, cv::Size(640, 480));
  EXPECT_EQ(small.output.width, 640);
  EXPECT_EQ(small.output.height, 480 + small.header_height);
  EXPECT_GT(small.header_height, 0);
  EXPECT_EQ(single.layout({640, 480}).scale, 1);
  // Odd sizes are rounded up to even (H.264 needs it).
  const cv::Size odd = single.output_size({641, 481});
  EXPECT_EQ(odd.width % 2, 0);
  EXPECT_EQ(odd.height % 2, 0);

  cfg.panels = true;
  Renderer panels(cfg);
  EXPECT_EQ(panels.output_size({320, 240}).width, 3 * 640);
  EXPECT_EQ(panels.output_size({320, 240}).height, single.output_size({320, 240}).height);

  // render() returns exactly output_size().
  const auto scene = test::make_render_scene({320, 240});
  EXPECT_EQ(panels.render(scene.input()).size(), panels.output_size({320, 240}));
  EXPECT_EQ(single.render(scene.input()).size(), single.output_size({320, 240}));
  cfg.panels = false;
  cfg.scale = 3;
  EXPECT_EQ(Renderer(cfg).output_size({100, 50}).width, 300);
  // Large frames are halved until they fit downscale_above.
  EXPECT_EQ(single.layout({1920, 1080}).scale, 0.5);
  EXPECT_EQ(single.layout({1920, 1080}).panel, cv::Size(960, 540));
  EXPECT_EQ(single.layout({3840, 2160}).panel, cv::Size(960, 540));
  EXPECT_EQ(single.layout({1280, 720}).scale, 1.0);
}

TEST(Render, ParticlesAreDrawnAtTheirPositionsColouredByWeight) {
  RenderConfig cfg;
  Renderer r(cfg);
  const Frame f = plain_frame({320, 240});
  std::vector<Particle> ps(2);
  ps[0].x = 60, ps[0].y = 50, ps[0].weight = 0.999f;  // heavy
  ps[1].x = 250, ps[1].y = 180, ps[1].weight = 0.001f;  // three decades lighter: the lowest colour
  const cv::Mat& img = r.render(RenderInput{f, nullptr, ps});
  const cv::Vec3b heavy = at(img, r.to_output({60, 50}, f.size(), 0));
  const cv::Vec3b light = at(img, r.to_output({250, 180}, f.size(), 0));
  EXPECT_EQ(heavy, r.weight_color(1.0));
  EXPECT_EQ(light, r.weight_color(0.0));
  EXPECT_GT(color_distance(heavy, light), 150);
  // Far from both the frame shows through, dimmed.
  const cv::Vec3b bg = at(img, r.to_output({160, 120}, f.size(), 0));
  const int dimmed = cvRound(120 * cfg.frame_brightness);
  EXPECT_NEAR(bg[0], dimmed, 1);
  EXPECT_NEAR(bg[2], dimmed, 1);
  // The dot has the configured radius: 2 output pixels right of the centre still coloured, 4 not.
  const cv::Point2d c = r.to_output({60, 50}, f.size(), 0);
  EXPECT_EQ(at(img, c + cv::Point2d(2, 0)), heavy);
  EXPECT_NE(at(img, c + cv::Point2d(4, 0)), heavy);
}

TEST(Render, ParticlePositionsAtEveryScale) {
  Renderer r{RenderConfig{}};
  for (const cv::Size size : {cv::Size(320, 240), cv::Size(640, 480), cv::Size(1920, 1080)}) {
    const Frame f = plain_frame(size);
    std::vector<Particle> ps(1);
    ps[0].x = size.width * 0.7f, ps[0].y = size.height * 0.3f, ps[0].weight = 1.0f;
    const cv::Mat& img = r.render(RenderInput{f, nullptr, ps});
    const cv::Point2d c = r.to_output({ps[0].x, ps[0].y}, size, 0);
    EXPECT_NEAR(c.x, img.cols * 0.7, 2.0) << size;
    EXPECT_EQ(at(img, c), r.weight_color(1.0)) << size;
    EXPECT_NE(at(img, c + cv::Point2d(0, 10)), r.weight_color(1.0)) << size;
  }
}

TEST(Render, HeavierParticlesAreDrawnOnTop) {
  Renderer r{RenderConfig{}};
  const Frame f = plain_frame({320, 240});
  // Same place, the heavy one first in the array: it must still end up on top.
  std::vector<Particle> ps(2);
  ps[0].x = ps[1].x = 100;
  ps[0].y = ps[1].y = 100;
  ps[0].weight = 0.9f;
  ps[1].weight = 0.0001f;
  const cv::Mat& img = r.render(RenderInput{f, nullptr, ps});
  EXPECT_EQ(at(img, r.to_output({100, 100}, f.size(), 0)), r.weight_color(1.0));
}

TEST(Render, ConfirmedTrackBoxAndIdLabel) {
  Renderer r{RenderConfig{}};
  const Frame f = plain_frame({320, 240}, {200, 200, 200});
  const cv::Rect2d box(100, 90, 60, 50);
  const std::vector<Track> tracks{confirmed_track(7, box)};
  const cv::Mat& img = r.render(RenderInput{f, nullptr, {}, {}, tracks});
  const cv::Vec3b color = to_vec(track_color(7));
  // The four edges at their midpoints.
  const cv::Size fs = f.size();
  EXPECT_EQ(at(img, r.to_output({box.x, box.y + box.height / 2}, fs, 0)), color);
  EXPECT_EQ(at(img, r.to_output({box.br().x, box.y + box.height / 2}, fs, 0)), color);
  EXPECT_EQ(at(img, r.to_output({box.x + box.width / 2, box.y}, fs, 0)), color);
  EXPECT_EQ(at(img, r.to_output({box.x + box.width / 2, box.br().y}, fs, 0)), color);
  // Inside the box the frame is untouched.
  EXPECT_NE(at(img, r.to_output({box.x + box.width / 2, box.y + box.height / 2}, fs, 0)), color);
  // The label: a filled patch of the track colour just above the box's top-left corner,
  // with the id written on it in white or black.
  const cv::Point2d tl = r.to_output(box.tl(), fs, 0);
  const cv::Rect label_area(cvRound(tl.x) - 3, cvRound(tl.y) - 34, 40, 32);
  EXPECT_GT(count_color(img, label_area, color), 150);
  EXPECT_GT(count_text(img, label_area), 15);
  // Nothing of the track colour well above the label, and no text next to the box.
  EXPECT_EQ(count_color(img, label_area - cv::Point(0, 60), color), 0);
  EXPECT_EQ(count_text(img, label_area + cv::Point(200, 0)), 0);
}

TEST(Render, LabelMovesWhenTheBoxTouchesTheTop) {
  Renderer r{RenderConfig{}};
  const Frame f = plain_frame({320, 240}, {200, 200, 200});
  const cv::Rect2d box(100, 0, 60, 50);
  const std::vector<Track> tracks{confirmed_track(2, box)};
  const cv::Mat& img = r.render(RenderInput{f, nullptr, {}, {}, tracks});
  const RenderLayout L = r.layout(f.size());
  // No room above: the label goes below the box instead, not off the panel into the header.
  const cv::Point2d bl = r.to_output({box.x, box.br().y}, f.size(), 0);
  const cv::Rect below(cvRound(bl.x) - 3, cvRound(bl.y) + 1, 40, 32);
  EXPECT_GT(count_color(img, below, to_vec(track_color(2))), 150);
  EXPECT_GT(count_text(img, below), 15);
  EXPECT_EQ(count_color(img, cv::Rect(0, 0, img.cols, L.header_height), to_vec(track_color(2))), 0);
}

TEST(Render, LabelsOfNeighboursDoNotOverlap) {
  Renderer r{RenderConfig{}};
  const Frame f = plain_frame({320, 240}, {200, 200, 200});
  // Two boxes side by side whose default (above-left) label spots would collide.
  const Track a = confirmed_track(1, {100, 100, 6, 40}), b = confirmed_track(2, {102, 100, 30, 40});
  const cv::Point2d tl = r.to_output({90, 70}, f.size(), 0);
  const cv::Rect above(cvRound(tl.x), cvRound(tl.y), 120, 58);  // the band above both boxes
  const std::vector<Track> alone{a}, both{a, b};
  const int label_a = count_color(r.render(RenderInput{f, nullptr, {}, {}, alone}), above, to_vec(track_color(1)));
  const cv::Mat& img = r.render(RenderInput{f, nullptr, {}, {}, both});
  EXPECT_GT(label_a, 150);
  EXPECT_EQ(count_color(img, above, to_vec(track_color(1))), label_a);  // not covered by label 2
  EXPECT_GT(count_color(img, above, to_vec(track_color(2))), 150);      // and label 2 is there too
}

TEST(Render, TentativeAndEndedTracksNotDrawnByDefault) {
  RenderConfig cfg;
  Renderer r(cfg);
  const Frame f = plain_frame({320, 240});
  Track tentative = confirmed_track(4, {50, 50, 80, 60});
  tentative.state = TrackState::Tentative;
  Track ended = confirmed_track(5, {180, 100, 50, 50});
  ended.state = TrackState::Ended;
  const std::vector<Track> tracks{tentative, ended};
  const cv::Mat with = r.render(RenderInput{f, nullptr, {}, {}, tracks}).clone();
  const cv::Mat without = r.render(RenderInput{f}).clone();
  EXPECT_EQ(cv::norm(with, without, cv::NORM_INF), 0.0);

  cfg.draw_tentative = true;
  Renderer r2(cfg);
  const cv::Mat drawn = r2.render(RenderInput{f, nullptr, {}, {}, tracks}).clone();
  const cv::Point2d left_edge = r2.to_output({50, 80}, f.size(), 0);
  EXPECT_NE(at(drawn, left_edge), at(without, left_edge));
  // Ended tracks stay hidden even then.
  const cv::Point2d ended_edge = r2.to_output({180, 125}, f.size(), 0);
  EXPECT_EQ(at(drawn, ended_edge), at(without, ended_edge));
}

TEST(Render, TrailOfRecentCentres) {
  RenderConfig cfg;
  Renderer r(cfg);
  const Frame f = plain_frame({320, 240}, {40, 40, 40});
  Track t = confirmed_track(9, {200, 100, 40, 40});
  for (int k = 0; k < 10; ++k) t.trail.emplace_back(60 + k * 16, 120);  // a horizontal trail
  const std::vector<Track> tracks{t};
  const cv::Mat& img = r.render(RenderInput{f, nullptr, {}, {}, tracks});
  // A point on the newer half of the trail, well outside the box.
  const cv::Point2d p = r.to_output({170, 120}, f.size(), 0);
  EXPECT_LT(color_distance(at(img, p), to_vec(track_color(9))), 40);
  cfg.trail_length = 0;
  Renderer none(cfg);
  EXPECT_GT(color_distance(at(none.render(RenderInput{f, nullptr, {}, {}, tracks}), p), to_vec(track_color(9))), 100);
}

TEST(Render, ClusterEllipseAtTwoSigma) {
  Renderer r{RenderConfig{}};
  const Frame f = plain_frame({320, 240}, {0, 0, 0});
  Cluster c;
  c.mean = {160, 120};
  c.covariance = cv::Matx22d(100, 0, 0, 25);  // sigma 10 along x, 5 along y
  const std::vector<Cluster> clusters{c};
  const cv::Mat& img = r.render(RenderInput{f, nullptr, {}, clusters});
  cv::Mat grey;
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  auto bright_near = [&](cv::Point2d p) {
    double m = 0;
    cv::minMaxLoc(grey(cv::Rect(cvRound(p.x) - 1, cvRound(p.y) - 1, 3, 3)), nullptr, &m);
    return m;
  };
  EXPECT_GT(bright_near(r.to_output({180, 120}, f.size(), 0)), 150);  // mean + 2 sigma_x
  EXPECT_GT(bright_near(r.to_output({140, 120}, f.size(), 0)), 150);
  EXPECT_GT(bright_near(r.to_output({160, 130}, f.size(), 0)), 150);  // mean + 2 sigma_y
  EXPECT_LT(bright_near(r.to_output({160, 140}, f.size(), 0)), 10);   // 4 sigma_y: empty
  EXPECT_LT(bright_near(r.to_output({170, 126}, f.size(), 0)), 10);   // inside, off the marker
}

TEST(Render, PanelsShowTheDifferenceImages) {
  RenderConfig cfg;
  cfg.panels = true;
  Renderer r(cfg);
  const Frame f = plain_frame({320, 240});
  const RenderLayout L = r.layout(f.size());

  // First frame: both difference panels black.
  const cv::Mat first = r.render(RenderInput{f}).clone();
  // (The first two columns of the second and third panels are the separator.)
  const cv::Rect raw_roi(0, L.header_height, L.panel.width, L.panel.height);
  const cv::Rect comp_roi(L.panel.width + 2, L.header_height, L.panel.width - 2, L.panel.height);
  EXPECT_EQ(cv::countNonZero(first(raw_roi).reshape(1)), 0);
  EXPECT_EQ(cv::countNonZero(first(comp_roi).reshape(1)), 0);

  MotionEvidence ev;
  ev.trusted = true;
  ev.diff = cv::Mat::zeros(f.size(), CV_32F);
  ev.raw_diff = cv::Mat::zeros(f.size(), CV_32F);
  ev.valid = cv::Mat(f.size(), CV_8U, cv::Scalar(255));
  ev.diff(cv::Rect(100, 100, 20, 20)).setTo(0.5);    // strong compensated evidence
  ev.raw_diff(cv::Rect(20, 20, 20, 20)).setTo(0.5);  // raw difference elsewhere
  ev.valid.colRange(300, 320).setTo(0);              // invalid strip on the right
  const cv::Mat& img = r.render(RenderInput{f, &ev});
  const cv::Vec3b zero = at(img, r.to_output({60, 60}, f.size(), 1));
  const cv::Vec3b strong = at(img, r.to_output({110, 110}, f.size(), 1));
  const cv::Vec3b invalid = at(img, r.to_output({310, 110}, f.size(), 1));
  EXPECT_GT(color_distance(strong, zero), 200);
  EXPECT_GT(color_distance(invalid, zero), 30);
  EXPECT_NE(invalid, strong);
  // The raw panel shows raw_diff, not diff.
  EXPECT_EQ(at(img, r.to_output({30, 30}, f.size(), 0)), strong);
  EXPECT_EQ(at(img, r.to_output({110, 110}, f.size(), 0)), zero);
  // Small values are visible: 0.05 is well above black with the default display range.
  ev.diff(cv::Rect(200, 100, 20, 20)).setTo(0.05);
  const cv::Mat& img2 = r.render(RenderInput{f, &ev});
  EXPECT_GT(color_distance(at(img2, r.to_output({210, 110}, f.size(), 1)), zero), 60);
}

TEST(Render, UntrustedEvidenceAndFailedEgoMotionAreFlagged) {
  RenderConfig cfg;
  cfg.panels = true;
  Renderer r(cfg);
  auto scene = test::make_render_scene({320, 240});
  const RenderLayout L = r.layout(scene.frame.size());
  const cv::Rect header(0, 0, L.output.width, L.header_height);
  // The warning colour is orange; the header is otherwise grey text and the colour bars.
  auto orange = [&](const cv::Mat& img) {
    cv::Mat hsv, mask;
    cv::cvtColor(img(header), hsv, cv::COLOR_BGR2HSV);
    cv::inRange(hsv, cv::Scalar(10, 150, 150), cv::Scalar(25, 255, 255), mask);
    // Ignore the legends (right part of each panel's header slot).
    int n = 0;
    for (int i = 0; i < 3; ++i) n += cv::countNonZero(mask(cv::Rect(i * L.panel.width, 0, L.panel.width / 2, L.header_height)));
    return n;
  };
  EXPECT_EQ(orange(r.render(scene.input())), 0);
  scene.evidence.trusted = false;
  EXPECT_GT(orange(r.render(scene.input())), 50);
  scene.evidence.trusted = true;
  scene.ego.ok = false;
  scene.ego.message = "9 features, need 12";
  // Ego summary is right-aligned on line 1 in panel mode: look at the whole header there.
  cv::Mat hsv, mask;
  cv::cvtColor(r.render(scene.input())(cv::Rect(0, 0, L.output.width, L.line_height)), hsv, cv::COLOR_BGR2HSV);
  cv::inRange(hsv, cv::Scalar(10, 150, 150), cv::Scalar(25, 255, 255), mask);
  EXPECT_GT(cv::countNonZero(mask), 50);
}

TEST(Render, ReusesItsBuffer) {
  RenderConfig cfg;
  cfg.panels = true;
  Renderer r(cfg);
  const auto scene = test::make_render_scene({320, 240});
  const uchar* first = r.render(scene.input()).data;
  const uchar* second = r.render(scene.input()).data;
  EXPECT_EQ(first, second);
}

TEST(Render, RenderingIsDeterministic) {
  const auto scene = test::make_render_scene({320, 240});
  RenderConfig cfg;
  cfg.panels = true;
  Renderer a(cfg), b(cfg);
  EXPECT_EQ(cv::norm(a.render(scene.input()), b.render(scene.input()), cv::NORM_INF), 0.0);
}

TEST(Render, MaxParticlesZeroDrawsNone) {
  RenderConfig cfg;
  cfg.max_particles = 0;
  Renderer r(cfg);
  const auto scene = test::make_render_scene({320, 240});
  const Frame& f = scene.frame;
  const cv::Mat none = r.render(RenderInput{f, nullptr, {}, scene.clusters, scene.tracks}).clone();
  // Same header text: the particle count is in it, so compare the panel only.
  const cv::Mat with = r.render(RenderInput{f, nullptr, scene.particles, scene.clusters, scene.tracks});
  const RenderLayout L = r.layout(f.size());
  const cv::Rect panel(0, L.header_height, L.panel.width, L.panel.height);
  EXPECT_EQ(cv::norm(none(panel), with(panel), cv::NORM_INF), 0.0);
}

TEST(Render, TrackColoursAreStableAndDistinct) {
  EXPECT_EQ(track_color(5), track_color(5));
  for (int a = 1; a <= 12; ++a) {
    EXPECT_NE(to_vec(track_color(a)), to_vec(track_color(a + 1)));
    EXPECT_GT(color_distance(to_vec(track_color(a)), to_vec(track_color(a + 1))), 80) << a;
  }
}

TEST(Render, BadConfigNamesTheKey) {
  RenderConfig cfg;
  cfg.particle_radius = -1;
  try {
    Renderer r(cfg);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("render.particle_radius"), std::string::npos) << e.what();
  }
  EXPECT_EQ(parse_enum<ColorMapKind>("inferno"), ColorMapKind::Inferno);
  EXPECT_THROW((void)parse_enum<ColorMapKind>("rainbow-ish"), ConfigError);
}

TEST(Render, GreyOnlyFramesAndEvidenceOfTheWrongSize) {
  Renderer r{RenderConfig{}};
  Frame f;
  f.gray = cv::Mat(240, 320, CV_8U, cv::Scalar(200));
  const cv::Mat& img = r.render(RenderInput{f});
  EXPECT_EQ(img.size(), r.output_size(f.gray.size()));
  MotionEvidence ev;
  ev.diff = cv::Mat::zeros(100, 100, CV_32F);
  EXPECT_THROW(r.render(RenderInput{f, &ev}), std::invalid_argument);
}

TEST(Render, TinyFramesStillRender) {
  // Too small for the legends and most of the text: they are dropped or clipped, never drawn
  // outside the image.
  for (const bool panels : {false, true}) {
    RenderConfig cfg;
    cfg.panels = panels;
    Renderer r(cfg);
    const auto scene = test::make_render_scene({24, 16});
    const cv::Mat& img = r.render(scene.input());
    EXPECT_EQ(img.size(), r.output_size({24, 16}));
  }
}

// Writes example frames for a person to look at (and for docs/render_example.png).
TEST(Render, WritesExampleImages) {
  const auto dir = test::scratch("render");
  for (const cv::Size size : {cv::Size(320, 240), cv::Size(854, 480)}) {
    const auto scene = test::make_render_scene(size);
    for (const bool panels : {false, true}) {
      RenderConfig cfg;
      cfg.panels = panels;
      Renderer r(cfg);
      const std::string name = "example_" + std::to_string(size.width) + "x" + std::to_string(size.height) +
                               (panels ? "_panels" : "") + ".png";
      ASSERT_TRUE(cv::imwrite((dir / name).string(), r.render(scene.input())));
    }
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "example_320x240_panels.png"));
}
