// egotrack synth OUTDIR: writes a synthetic sequence with ground truth (frames, gt.txt,
// ego_gt.csv).
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli.hpp"
#include "egotrack/error.hpp"
#include "egotrack/synth.hpp"

namespace {

struct SynthOptions {
  std::string outdir;
  egotrack::SynthConfig config;
  std::string camera = "mixed";
  std::string size = "320x240";
  std::string format = "png";
  int jpeg_quality = 90;
  long long seed = 1;
};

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
  cmd->add_option("--camera", opt->camera, "Camera motion: pan|zoom|rotate|shake|forward|mixed")->capture_default_str();
  cmd->add_option("--size", opt->size, "Frame size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--seed", opt->seed, "Random seed (same seed, same bytes)")->capture_default_str();
  cmd->add_option("--noise", opt->config.noise_sigma, "Sensor noise std, grey levels")->capture_default_str();
  cmd->add_option("--camera-speed", opt->config.camera_speed, "Scale of the camera motion (0 = static)")
      ->capture_default_str();
  cmd->add_option("--format", opt->format, "Frame files: png|jpg")->capture_default_str();
  cmd->add_option("--jpeg-quality", opt->jpeg_quality, "JPEG quality for --format jpg (1-100)")->capture_default_str();
  cmd->callback([opt] {
    using egotrack::ConfigError;
    auto cfg = opt->config;
    try {
      cfg.camera = egotrack::parse_camera_motion(opt->camera);
    } catch (const ConfigError&) {
      throw ConfigError(fmt::format("--camera '{}' must be one of pan, zoom, rotate, shake, forward, mixed", opt->camera));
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
                               std::pair{"synth.noise_sigma", "--noise"}, std::pair{"synth.camera_speed", "--camera-speed"}}) {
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
