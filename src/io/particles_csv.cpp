#include "egotrack/io/particles_csv.hpp"

#include <cstdio>
#include <iterator>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "egotrack/core/error.hpp"
#include "io/csv.hpp"

namespace egotrack {
namespace {
constexpr std::string_view kSizeLine = "# egotrack particles, frame size ";
constexpr std::string_view kHeader = "frame,x,y,weight";
}  // namespace

ParticleCsvWriter::ParticleCsvWriter(const std::filesystem::path& path, cv::Size size) : file_(path) {
  file_.stream() << kSizeLine << size.width << 'x' << size.height << '\n' << kHeader << '\n';
}

void ParticleCsvWriter::write(int frame, std::span<const Particle> particles, cv::Point2d scale) {
  if (file_.committed()) throw std::logic_error("ParticleCsvWriter::write after close()");
  fmt::memory_buffer buf;
  // Hundredths of a pixel are below any mask's resolution; 6 digits keep weights of 1e-6.
  for (const Particle& p : particles) {
    fmt::format_to(std::back_inserter(buf), "{},{:.2f},{:.2f},{:.6g}\n", frame, p.x * scale.x, p.y * scale.y, p.weight);
  }
  file_.stream().write(buf.data(), static_cast<std::streamsize>(buf.size()));
}

void ParticleCsvWriter::flush() { file_.flush(); }
void ParticleCsvWriter::close() { file_.commit(); }

ParticleLog read_particles_csv(const std::filesystem::path& path) {
  using csv::LineError, csv::to_double, csv::to_int;
  std::ifstream in = csv::open_for_reading(path);
  ParticleLog log;
  bool sized = false, header = false;
  csv::for_each_line(in, path, [&](std::string_view line, int) {
    if (line.empty()) return;
    if (!sized) {
      int w = 0, h = 0;
      char rest = 0;
      const std::string size(line.substr(std::min(line.size(), kSizeLine.size())));
      if (line.substr(0, kSizeLine.size()) != kSizeLine || std::sscanf(size.c_str(), "%dx%d%c", &w, &h, &rest) != 2 ||
          w <= 0 || h <= 0) {
        throw LineError{fmt::format("expected '{}WIDTHxHEIGHT' (an egotrack particles file)", kSizeLine)};
      }
      log.size = {w, h};
      sized = true;
      return;
    }
    if (line.front() == '#') return;
    if (!header) {
      if (line != kHeader) throw LineError{fmt::format("expected the header '{}'", kHeader)};
      header = true;
      return;
    }
    const auto f = csv::split(line);
    if (f.size() != 4) throw LineError{fmt::format("expected 4 fields ({}), found {}", kHeader, f.size())};
    const int frame = to_int(f[0], "frame");
    Particle p;
    p.x = static_cast<float>(to_double(f[1], "x"));
    p.y = static_cast<float>(to_double(f[2], "y"));
    p.weight = static_cast<float>(to_double(f[3], "weight"));
    if (p.weight < 0) throw LineError{fmt::format("weight {} is negative", f[3])};
    if (log.frames.empty() || log.frames.back().frame != frame) {
      if (!log.frames.empty() && frame < log.frames.back().frame) {
        throw LineError{fmt::format("frame {} after frame {}: frames must be in increasing order", frame,
                                    log.frames.back().frame)};
      }
      log.frames.push_back({frame, {}});
    }
    log.frames.back().particles.push_back(p);
  });
  if (!header) throw InputError(fmt::format("{}: no '{}' header: not an egotrack particles file", path.string(), kHeader));
  return log;
}

}  // namespace egotrack
