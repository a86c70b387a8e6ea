#include "egotrack/io/mot.hpp"

#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "egotrack/core/error.hpp"
#include "io/csv.hpp"

namespace egotrack {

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

std::vector<BoxRecord> read_mot(const std::filesystem::path& path) {
  using csv::LineError, csv::to_double, csv::to_int;
  std::ifstream in = csv::open_for_reading(path);
  std::vector<BoxRecord> out;
  csv::for_each_line(in, path, [&](std::string_view line, int) {
    if (line.empty() || line.front() == '#') return;
    const auto f = csv::split(line);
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
  });
  return out;
}

}  // namespace egotrack
