// egotrack synth OUTDIR: writes a synthetic sequence with ground truth (frames, gt.txt,
// ego_gt.csv).
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/synthetic/scene3d.hpp"
#include "egotrack/synthetic/planar_scene.hpp"

namespace {

struct SynthOptions {
  std::string outdir;
  egotrack::SynthConfig config;
  std::string camera = "mixed";
  std::string size = "320x240";
  std::string format = "png";
  int jpeg_quality = 90;
  long long seed = 1;
  // --scene 3d (egotrack/scene3d.hpp): pinhole camera through a planar 3-D world.
  std::string scene = "2d";
  std::string path = "forward";
  std::string layout = "blocks";
  double speed = 0.4, yaw_amplitude = 3.0, yaw_rate = 1.0;
  double coverage = 0.2;
  double imu_rotation_noise = 0.0;
  double imu_translation_noise = 0.0;
  bool stereo = false;
  double baseline = 0.12;
};

cv::Size parse_size(const std::string& text);

/// --scene 3d: frames, masks/, gt.txt, camera_gt.csv, K.yaml, imu.csv.
void run_scene3d(const SynthOptions& opt, const CLI::App& cmd) {
  using egotrack::ConfigError;
  egotrack::Scene3dConfig c;
  c.frames = opt.config.frames;
  c.objects = opt.config.objects;
  c.noise_sigma = opt.config.noise_sigma;
  c.seed = static_cast<unsigned>(opt.seed);
  if (cmd.count("--size")) c.size = parse_size(opt.size);  // else the 3-D default, 640x480
  try {
    c.path = egotrack::parse_enum<egotrack::CameraPath>(opt.path);
  } catch (const ConfigError&) {
    throw ConfigError(fmt::format("--path '{}' must be one of forward, turning, lateral", opt.path));
  }
  c.object_coverage = opt.coverage;
  try {
    c.layout = egotrack::parse_enum<egotrack::SceneLayout>(opt.layout);
  } catch (const ConfigError&) {
    throw ConfigError(fmt::format("--layout '{}' must be one of {}", opt.layout,
                                  egotrack::enum_choices<egotrack::SceneLayout>()));
  }
  c.speed = opt.speed;
  c.yaw_amplitude_deg = opt.yaw_amplitude;
  c.yaw_rate_deg = opt.yaw_rate;
  c.imu_rotation_noise_deg = opt.imu_rotation_noise;
  c.imu_translation_noise = opt.imu_translation_noise;
  c.stereo = opt.stereo;
  c.stereo_baseline = opt.baseline;
  try {
    egotrack::validate(c);
  } catch (const ConfigError& e) {
    std::string msg = e.what();
    for (auto [key, flag] : {std::pair{"scene3d.frames", "--frames"}, std::pair{"scene3d.objects", "--objects"},
                             std::pair{"scene3d.noise_sigma", "--noise"}, std::pair{"scene3d.object_coverage", "--coverage"},
                             std::pair{"scene3d.imu_rotation_noise_deg", "--imu-rotation-noise"},
                             std::pair{"scene3d.imu_translation_noise", "--imu-translation-noise"},
                             std::pair{"scene3d.stereo_baseline", "--baseline"}, std::pair{"scene3d.speed", "--speed"},
                             std::pair{"scene3d.yaw_amplitude_deg", "--yaw-amplitude"},
                             std::pair{"scene3d.yaw_rate_deg", "--yaw-rate"}}) {
      if (msg.rfind(key, 0) == 0) msg = flag + msg.substr(std::string(key).size());
    }
    throw ConfigError(msg);
  }
  const auto seq = egotrack::generate_scene3d(c);
  egotrack::write_scene3d(seq, opt.outdir);
  if (!egotrack::cli::global_options().quiet) {
    std::printf("wrote %zu frames (%dx%d, 3-D %s scene, path %s, seed %u) with masks/, gt.txt (%zu boxes), "
                "camera_gt.csv, K.yaml%s and imu.csv to %s\n",
                seq.frames.size(), c.size.width, c.size.height, std::string(egotrack::to_string(c.layout)).c_str(),
                std::string(egotrack::to_string(c.path)).c_str(), c.seed,
                seq.ground_truth.size(), c.stereo ? ", right/, disparity/, calib.yaml" : "", opt.outdir.c_str());
  }
}

cv::Size parse_size(const std::string& text) {
  int w = 0, h = 0;
  char x = 0, rest = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &rest) != 3 || (x != 'x' && x != 'X'))
    throw egotrack::ConfigError(fmt::format("--size '{}' must be WIDTHxHEIGHT, e.g. 320x240", text));
  if (w < 32 || h < 32 || w > 4096 || h > 4096)
    throw egotrack::ConfigError(fmt::format("--size {}x{}: each side must be in [32, 4096]", w, h));
  return {w, h};
}

void setup(CLI::App& app) {
  auto opt = std::make_shared<SynthOptions>();
  auto* cmd = app.add_subcommand("synth", "Write a synthetic sequence with ground truth (frames, gt.txt, ego_gt.csv)");
  cmd->add_option("OUTDIR", opt->outdir, "Output folder (created)")->required();
  cmd->add_option("--frames", opt->config.frames, "Number of frames (>= 2)")->capture_default_str();
  cmd->add_option("--objects", opt->config.objects, "Independently moving objects (0-64)")->capture_default_str();
  cmd->add_option("--camera", opt->camera, fmt::format("Camera motion: {}", egotrack::enum_choices<egotrack::CameraMotion>()))->capture_default_str();
  cmd->add_option("--size", opt->size, "Frame size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--seed", opt->seed, "Random seed (same seed, same bytes)")->capture_default_str();
  cmd->add_option("--noise", opt->config.noise_sigma, "Sensor noise std, grey levels")->capture_default_str();
  cmd->add_option("--camera-speed", opt->config.camera_speed, "Scale of the camera motion (0 = static)")
      ->capture_default_str();
  cmd->add_option("--background", opt->config.background,
                  "A photo as the background instead of the procedural texture (scaled to cover the view)");
  cmd->add_option("--background-contrast", opt->config.background_contrast,
                  "Contrast of the background around its mean, (0, 1] (small = weakly textured)")
      ->capture_default_str();
  cmd->add_option("--object-size-max", opt->config.object_size_max, "Largest object side, share of the frame width")
      ->capture_default_str();
  cmd->add_option("--object-contrast", opt->config.object_contrast,
                  "Object texture against the background's, [0, 1] (1 = distinct colours and patterns)")
      ->capture_default_str();
  cmd->add_option("--format", opt->format, "Frame files: png|jpg")->capture_default_str();
  cmd->add_option("--jpeg-quality", opt->jpeg_quality, "JPEG quality for --format jpg (1-100)")->capture_default_str();
  cmd->add_option("--scene", opt->scene, "2d (warped canvas) or 3d (pinhole camera in a planar 3-D world)")
      ->capture_default_str();
  cmd->add_option("--path", opt->path, fmt::format("3d: camera path, {}", egotrack::enum_choices<egotrack::CameraPath>()))->capture_default_str();
  cmd->add_option("--layout", opt->layout,
                  fmt::format("3d: the static world, {} (street: walkers on sidewalks and crossing, parked vehicles; "
                              "--objects walkers)",
                              egotrack::enum_choices<egotrack::SceneLayout>()))
      ->capture_default_str();
  cmd->add_option("--speed", opt->speed, "3d: camera speed, metres per frame")->capture_default_str();
  cmd->add_option("--yaw-amplitude", opt->yaw_amplitude, "3d forward path: amplitude of the sinusoidal yaw, degrees")
      ->capture_default_str();
  cmd->add_option("--yaw-rate", opt->yaw_rate, "3d turning path: yaw per frame, degrees")->capture_default_str();
  cmd->add_option("--coverage", opt->coverage, "3d: share of the image the objects cover (0-0.8)")
      ->capture_default_str();
  cmd->add_option("--imu-rotation-noise", opt->imu_rotation_noise, "3d: IMU rotation noise per frame, degrees")
      ->capture_default_str();
  cmd->add_option("--imu-translation-noise", opt->imu_translation_noise, "3d: IMU translation noise per frame, metres")
      ->capture_default_str();
  cmd->add_flag("--stereo", opt->stereo,
                "3d: also render a right camera (right/), ground-truth disparity (disparity/) and calib.yaml");
  cmd->add_option("--baseline", opt->baseline, "3d --stereo: stereo baseline, metres")->capture_default_str();
  cmd->callback([opt, cmd] {
    using egotrack::ConfigError;
    if (opt->scene != "2d" && opt->scene != "3d")
      throw ConfigError(fmt::format("--scene '{}' must be 2d or 3d", opt->scene));
    if (opt->seed < 0 || opt->seed > 0xFFFFFFFFLL)
      throw ConfigError(fmt::format("--seed {} must be in [0, 4294967295]", opt->seed));
    if (opt->scene == "3d") {
      run_scene3d(*opt, *cmd);
      return;
    }
    auto cfg = opt->config;
    try {
      cfg.camera = egotrack::parse_enum<egotrack::CameraMotion>(opt->camera);
    } catch (const ConfigError&) {
      throw ConfigError(fmt::format("--camera '{}' must be one of {}", opt->camera,
                                    egotrack::enum_choices<egotrack::CameraMotion>()));
    }
    cfg.size = parse_size(opt->size);
    if (opt->seed < 0 || opt->seed > 0xFFFFFFFFLL)
      throw ConfigError(fmt::format("--seed {} must be in [0, 4294967295]", opt->seed));
    cfg.seed = static_cast<unsigned>(opt->seed);
    if (opt->format != "png" && opt->format != "jpg")
      throw ConfigError(fmt::format("--format '{}' must be png or jpg", opt->format));
    if (opt->jpeg_quality < 1 || opt->jpeg_quality > 100)
      throw ConfigError(fmt::format("--jpeg-quality {} must be in [1, 100]", opt->jpeg_quality));
    // Name the option, not the config key, in errors about the values the user typed.
    try {
      egotrack::validate(cfg);
    } catch (const ConfigError& e) {
      std::string msg = e.what();
      for (auto [key, flag] : {std::pair{"synth.frames", "--frames"}, std::pair{"synth.objects", "--objects"},
                               std::pair{"synth.noise_sigma", "--noise"}, std::pair{"synth.camera_speed", "--camera-speed"},
                               std::pair{"synth.background_contrast", "--background-contrast"},
                               std::pair{"synth.object_size_max", "--object-size-max"},
                               std::pair{"synth.object_contrast", "--object-contrast"}}) {
        if (msg.rfind(key, 0) == 0) msg = flag + msg.substr(std::string(key).size());
      }
      throw ConfigError(msg);
    }
    const auto seq = egotrack::generate_synthetic(cfg);
    egotrack::SynthWriteOptions w;
    w.extension = opt->format;
    w.jpeg_quality = opt->jpeg_quality;
    egotrack::write_synthetic(seq, opt->outdir, w);
    if (!egotrack::cli::global_options().quiet) {
      std::printf("wrote %zu frames (%dx%d, camera %s, seed %u) as %s/frame_%06d.%s ... frame_%06zu.%s\n",
                  seq.frames.size(), cfg.size.width, cfg.size.height, std::string(egotrack::to_string(cfg.camera)).c_str(),
                  cfg.seed, opt->outdir.c_str(), 1, opt->format.c_str(), seq.frames.size(), opt->format.c_str());
      std::printf("wrote %s/gt.txt (%zu boxes of %d objects) and %s/ego_gt.csv (%zu warps)\n", opt->outdir.c_str(),
                  seq.ground_truth.size(), cfg.objects, opt->outdir.c_str(), seq.ego_truth.size());
    }
  });
}

const bool registered = egotrack::cli::register_command(20, setup);

}  // namespace
