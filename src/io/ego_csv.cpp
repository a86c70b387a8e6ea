#include "egotrack/io/ego_csv.hpp"

#include <iterator>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_set>

#include <fmt/format.h>

#include "egotrack/core/error.hpp"
#include "io/csv.hpp"

namespace egotrack {
namespace {
constexpr std::string_view kEgoHeader = "frame,model,ok,inliers,rms,h11,h12,h13,h21,h22,h23,h31,h32,h33";
constexpr std::string_view kEgoParams = ",a0,a1,a2,a3,a4,a5,a6,a7,a8,a9";
}  // namespace

EgoCsvWriter::EgoCsvWriter(const std::filesystem::path& path) : file_(path) {
  file_.stream() << kEgoHeader << kEgoParams << '\n';
}

EgoCsvRow to_ego_csv_row(int frame, const EgoMotion& m) {
  EgoCsvRow row;
  row.frame = frame;
  row.model = m.warp.model;
  row.ok = m.ok;
  row.inliers = m.inliers;
  row.rms = m.rms;
  row.warp = m.warp;
  return row;
}

void EgoCsvWriter::write(int frame, const EgoMotion& m) { write(to_ego_csv_row(frame, m)); }

void EgoCsvWriter::write(const EgoCsvRow& row) {
  if (file_.committed()) throw std::logic_error("EgoCsvWriter::write after close()");
  fmt::memory_buffer buf;
  fmt::format_to(std::back_inserter(buf), "{},{},{},{},{:.6g}", row.frame, to_string(row.warp.model), row.ok ? 1 : 0,
                 row.inliers, row.rms);
  for (int i = 0; i < 9; ++i) fmt::format_to(std::back_inserter(buf), ",{:.10g}", row.warp.H_cur_prev(i / 3, i % 3));
  for (double a : row.warp.params) fmt::format_to(std::back_inserter(buf), ",{:.10g}", a);
  buf.push_back('\n');
  file_.stream().write(buf.data(), static_cast<std::streamsize>(buf.size()));
}

void EgoCsvWriter::flush() { file_.flush(); }
void EgoCsvWriter::close() { file_.commit(); }

std::vector<EgoCsvRow> read_ego_csv(const std::filesystem::path& path) {
  using csv::LineError, csv::to_double, csv::to_int;
  std::ifstream in = csv::open_for_reading(path);
  std::vector<EgoCsvRow> out;
  bool header = false, with_params = false;
  std::unordered_set<int> seen;
  csv::for_each_line(in, path, [&](std::string_view line, int) {
    if (line.empty() || line.front() == '#') return;
    if (!header) {
      std::string expected(kEgoHeader);
      if (line == expected) {
        with_params = false;
      } else if (line == expected + std::string(kEgoParams)) {
        with_params = true;
      } else {
        throw LineError{fmt::format("header '{}' is not '{}[{}]'", line, kEgoHeader, kEgoParams)};
      }
      header = true;
      return;
    }
    const auto f = csv::split(line);
    const std::size_t want = with_params ? 24 : 14;
    if (f.size() != want) throw LineError{fmt::format("{} columns, expected {}", f.size(), want)};
    EgoCsvRow row;
    row.frame = to_int(f[0], "frame");
    try {
      row.model = parse_enum<WarpModelKind>(f[1]);
    } catch (const std::exception& e) {
      throw LineError{fmt::format("model: {}", e.what())};
    }
    const int ok = to_int(f[2], "ok");
    if (ok != 0 && ok != 1) throw LineError{fmt::format("ok '{}' must be 0 or 1", f[2])};
    row.ok = ok == 1;
    row.inliers = to_int(f[3], "inliers");
    row.rms = to_double(f[4], "rms");
    row.warp.model = row.model;
    for (int i = 0; i < 9; ++i) row.warp.H_cur_prev(i / 3, i % 3) = to_double(f[5 + static_cast<std::size_t>(i)], "h");
    if (with_params) {
      for (std::size_t i = 0; i < 10; ++i) row.warp.params[i] = to_double(f[14 + i], "a");
    } else {
      const auto& H = row.warp.H_cur_prev;
      row.warp.params.fill(0.0);
      const double s = H(2, 2) != 0 ? 1.0 / H(2, 2) : 1.0;
      switch (row.model) {
        case WarpModelKind::Homography:
          for (std::size_t i = 0; i < 8; ++i) row.warp.params[i] = H(static_cast<int>(i) / 3, static_cast<int>(i) % 3) * s;
          break;
        case WarpModelKind::Affine:
          for (std::size_t i = 0; i < 6; ++i) row.warp.params[i] = H(static_cast<int>(i) / 3, static_cast<int>(i) % 3);
          break;
        case WarpModelKind::Similarity:
          row.warp.params = {H(0, 0), H(1, 0), H(0, 2), H(1, 2), 0, 0, 0, 0, 0, 0};
          break;
        default:
          throw LineError{fmt::format("model {} needs the a0..a9 columns", to_string(row.model))};
      }
    }
    // One row per frame: a second one (two runs appended, a merge gone wrong) would be
    // scored twice or silently win.
    if (!seen.insert(row.frame).second) throw LineError{fmt::format("frame {} has a row already", row.frame)};
    out.push_back(row);
  });
  if (!header) throw InputError(fmt::format("{}: empty file, no header", path.string()));
  return out;
}

}  // namespace egotrack
