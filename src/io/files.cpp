#include "egotrack/io/files.hpp"

#include <charconv>
#include <cmath>
#include <string_view>
#include <system_error>

#include <fmt/format.h>

#include "egotrack/core/error.hpp"

namespace egotrack {

// ---------------------------------------------------------------- AtomicFile

AtomicFile::AtomicFile(std::filesystem::path path) : path_(std::move(path)) {
  part_ = path_;
  part_ += ".part";
  out_.open(part_, std::ios::out | std::ios::trunc | std::ios::binary);
  if (!out_) throw InputError(fmt::format("{}: cannot create file", part_.string()));
}

AtomicFile::AtomicFile(AtomicFile&& other) noexcept
    : path_(std::move(other.path_)), part_(std::move(other.part_)), out_(std::move(other.out_)),
      committed_(other.committed_) {
  other.moved_ = true;
}

AtomicFile::~AtomicFile() {
  // Keep the part file of an interrupted run (see the class comment); never throw.
  if (!moved_ && !committed_ && out_.is_open()) {
    out_.flush();
    out_.close();
  }
}

void AtomicFile::flush() {
  if (committed_) return;
  out_.flush();
  if (!out_) throw InputError(fmt::format("{}: write failed", part_.string()));
}

void AtomicFile::commit() {
  if (committed_) return;
  out_.flush();
  const bool good = static_cast<bool>(out_);
  out_.close();
  if (!good || out_.fail()) throw InputError(fmt::format("{}: write failed", part_.string()));
  std::error_code ec;
  std::filesystem::rename(part_, path_, ec);
  if (ec) throw InputError(fmt::format("{}: cannot rename to {}: {}", part_.string(), path_.string(), ec.message()));
  committed_ = true;
}

// ---------------------------------------------------------------- MOTChallenge

MotWriter::MotWriter(const std::filesystem::path& path, Kind kind) : file_(path), kind_(kind) {}

void MotWriter::write(const BoxRecord& r) {
  if (file_.committed()) throw std::logic_error("MotWriter::write after close()");
  const auto& b = r.box;
  std::string line;
  if (kind_ == Kind::Results) {
    line = fmt::format("{},{},{:.2f},{:.2f},{:.2f},{:.2f},{:.4f},-1,-1,-1\n", r.frame, r.id, b.x, b.y, b.width,
                       b.height, r.confidence);
  } else {
    line = fmt::format("{},{},{:.2f},{:.2f},{:.2f},{:.2f},{:g},{},1\n", r.frame, r.id, b.x, b.y, b.width, b.height,
                       r.confidence, r.object_class);
  }
  file_.stream() << line;
}

void MotWriter::write(const std::vector<BoxRecord>& records) {
  for (const auto& r : records) write(r);
}

void MotWriter::flush() { file_.flush(); }
void MotWriter::close() { file_.commit(); }

void write_mot(const std::filesystem::path& path, const std::vector<BoxRecord>& records) {
  MotWriter w(path, MotWriter::Kind::Results);
  w.write(records);
  w.close();
}

void write_ground_truth(const std::filesystem::path& path, const std::vector<BoxRecord>& records) {
  MotWriter w(path, MotWriter::Kind::GroundTruth);
  w.write(records);
  w.close();
}

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split_csv(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

struct LineError {
  std::string message;
};

double to_double(std::string_view s, std::string_view what) {
  double v = 0;
  const auto* end = s.data() + s.size();
  const auto [p, ec] = std::from_chars(s.data(), end, v);
  if (s.empty() || ec != std::errc{} || p != end || !std::isfinite(v))
    throw LineError{fmt::format("{} '{}' is not a number", what, s)};
  return v;
}

int to_int(std::string_view s, std::string_view what) {
  const double v = to_double(s, what);
  if (v != std::floor(v) || std::abs(v) > 2e9) throw LineError{fmt::format("{} '{}' is not an integer", what, s)};
  return static_cast<int>(v);
}

std::ifstream open_for_reading(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(fmt::format("{}: no such file", path.string()));
  if (std::filesystem::is_directory(path, ec)) throw InputError(fmt::format("{}: is a folder, not a file", path.string()));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open file", path.string()));
  return in;
}

bool skip_line(std::string_view s) { return s.empty() || s.front() == '#'; }

}  // namespace

std::vector<BoxRecord> read_mot(const std::filesystem::path& path) {
  std::ifstream in = open_for_reading(path);
  std::vector<BoxRecord> out;
  std::string raw;
  int line_no = 0;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string_view line = trim(raw);
    if (skip_line(line)) continue;
    try {
      const auto f = split_csv(line);
      if (f.size() < 6 || f.size() > 10)
        throw LineError{fmt::format("{} columns, expected 6 to 10 (frame,id,left,top,width,height,...)", f.size())};
      BoxRecord r;
      r.frame = to_int(f[0], "frame");
      if (r.frame < 1) throw LineError{fmt::format("frame {} (frames count from 1)", r.frame)};
      r.id = to_int(f[1], "id");
      r.box = cv::Rect2d(to_double(f[2], "left"), to_double(f[3], "top"), to_double(f[4], "width"),
                         to_double(f[5], "height"));
      if (r.box.width < 0 || r.box.height < 0)
        throw LineError{fmt::format("negative box size {}x{}", r.box.width, r.box.height)};
      r.confidence = f.size() >= 7 ? to_double(f[6], "confidence") : 1.0;
      r.object_class = (f.size() == 8 || f.size() == 9) ? to_int(f[7], "class") : -1;
      if (f.size() == 9) (void)to_double(f[8], "visibility");
      if (f.size() == 10) {
        (void)to_double(f[7], "x");
        (void)to_double(f[8], "y");
        (void)to_double(f[9], "z");
      }
      out.push_back(r);
    } catch (const LineError& e) {
      throw InputError(fmt::format("{}:{}: {}", path.string(), line_no, e.message));
    }
  }
  if (in.bad()) throw InputError(fmt::format("{}: read error", path.string()));
  return out;
}

// ---------------------------------------------------------------- ego CSV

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
  std::ifstream in = open_for_reading(path);
  std::vector<EgoCsvRow> out;
  std::string raw;
  int line_no = 0;
  bool header = false, with_params = false;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string_view line = trim(raw);
    if (skip_line(line)) continue;
    try {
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
        continue;
      }
      const auto f = split_csv(line);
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
      out.push_back(row);
    } catch (const LineError& e) {
      throw InputError(fmt::format("{}:{}: {}", path.string(), line_no, e.message));
    }
  }
  if (in.bad()) throw InputError(fmt::format("{}: read error", path.string()));
  if (!header) throw InputError(fmt::format("{}: empty file, no header", path.string()));
  return out;
}

}  // namespace egotrack
