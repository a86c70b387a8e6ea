#include "egotrack/io/dataset_layout.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/mot.hpp"
#include "io/csv.hpp"

namespace egotrack {

namespace fs = std::filesystem;

MotSeqInfo read_seqinfo(const fs::path& ini) {
  std::ifstream in = csv::open_for_reading(ini);
  MotSeqInfo info;
  bool in_sequence = false, seen_sequence = false;
  bool has_rate = false, has_width = false, has_height = false;
  csv::for_each_line(in, ini, [&](std::string_view line, int) {
    if (line.empty() || line.front() == ';' || line.front() == '#') return;
    if (line.front() == '[') {
      if (line.back() != ']') throw csv::LineError{fmt::format("unclosed section header '{}'", line)};
      in_sequence = line == "[Sequence]";
      seen_sequence = seen_sequence || in_sequence;
      return;
    }
    const auto eq = line.find('=');
    if (eq == std::string_view::npos) throw csv::LineError{fmt::format("expected key=value, got '{}'", line)};
    if (!in_sequence) return;  // other sections are not ours
    const auto key = csv::trim(line.substr(0, eq));
    const auto value = csv::trim(line.substr(eq + 1));
    auto positive_int = [&](std::string_view what) {
      const int v = csv::to_int(value, what);
      if (v < 1) throw csv::LineError{fmt::format("{} ({}) must be at least 1", what, v)};
      return v;
    };
    if (key == "name") {
      info.name = value;
    } else if (key == "imDir") {
      if (value.empty()) throw csv::LineError{"imDir is empty"};
      info.im_dir = value;
    } else if (key == "frameRate") {
      info.frame_rate = csv::to_double(value, "frameRate");
      if (!(info.frame_rate > 0 && info.frame_rate < 1000))
        throw csv::LineError{fmt::format("frameRate ({}) must lie in (0, 1000)", info.frame_rate)};
      has_rate = true;
    } else if (key == "seqLength") {
      info.length = positive_int("seqLength");
    } else if (key == "imWidth") {
      info.size.width = positive_int("imWidth");
      has_width = true;
    } else if (key == "imHeight") {
      info.size.height = positive_int("imHeight");
      has_height = true;
    } else if (key == "imExt") {
      info.im_ext = value;
    }
  });
  if (!seen_sequence) throw InputError(fmt::format("{}: no [Sequence] section", ini.string()));
  for (const auto& [has, key] : {std::pair{has_rate, "frameRate"}, {has_width, "imWidth"}, {has_height, "imHeight"}}) {
    if (!has) throw InputError(fmt::format("{}: [Sequence] has no {}", ini.string(), key));
  }
  return info;
}

namespace {

bool has_images(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return false;
  try {
    return !FrameSequence::list_images(folder).empty();
  } catch (const InputError&) {
    return false;
  }
}

std::vector<fs::path> subfolders(const fs::path& folder) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    std::error_code e2;
    if (name.empty() || name.front() == '.' || !entry.is_directory(e2)) continue;
    out.push_back(entry.path());
  }
  std::sort(out.begin(), out.end(), [](const fs::path& a, const fs::path& b) {
    return FrameSequence::natural_less(a.filename().string(), b.filename().string());
  });
  return out;
}

std::string folder_name(const fs::path& p) {
  fs::path q = p;
  if (q.filename().empty()) q = q.parent_path();
  const std::string name = fs::weakly_canonical(q).filename().string();
  return name.empty() ? "sequence" : name;
}

fs::path first_file(std::initializer_list<fs::path> candidates) {
  std::error_code ec;
  for (const auto& c : candidates) {
    if (fs::is_regular_file(c, ec)) return c;
  }
  return {};
}

DatasetSequence mot_sequence(const fs::path& dir) {
  const fs::path ini = dir / "seqinfo.ini";
  const MotSeqInfo info = read_seqinfo(ini);
  DatasetSequence s;
  s.layout = DatasetLayout::Mot;
  s.name = info.name.empty() ? folder_name(dir) : info.name;
  s.frames = dir / info.im_dir;
  if (!has_images(s.frames))
    throw InputError(fmt::format("{}: no frames in {} (imDir of {})", dir.string(), s.frames.string(), ini.string()));
  s.fps = info.frame_rate;
  s.size = info.size;
  s.length = info.length;
  s.gt = first_file({dir / "gt" / "gt.txt"});
  if (!s.gt.empty()) s.gt_format = GroundTruthFormat::Mot;
  return s;
}

/// A sequence of `layout` whose frames are `frames`, named after its folder.
DatasetSequence frames_of(DatasetLayout layout, const fs::path& frames) {
  DatasetSequence s;
  s.layout = layout;
  s.name = folder_name(frames);
  s.frames = frames;
  return s;
}

DatasetSequence kitti_sequence(const fs::path& frames, const fs::path& labels_dir) {
  DatasetSequence s = frames_of(DatasetLayout::Kitti, frames);
  s.gt = first_file({labels_dir / (s.name + ".txt")});
  if (!s.gt.empty()) s.gt_format = GroundTruthFormat::KittiLabels;
  s.fps = 10.0;  // KITTI's cameras run at 10 Hz
  return s;
}

DatasetSequence davis_sequence(const fs::path& frames, const fs::path& annotations_dir) {
  DatasetSequence s = frames_of(DatasetLayout::Davis, frames);
  const fs::path masks = annotations_dir / s.name;
  if (has_images(masks)) {
    s.gt = masks;
    s.gt_format = GroundTruthFormat::DavisMasks;
  }
  return s;
}

/// A plain folder of frames (or one holding img1/ or JPEGImages/ of frames, as the shared
/// copies of MOT and DAVIS sequences do); gt.txt beside the frames, in the folder or gt/gt.txt.
std::optional<DatasetSequence> plain_sequence(const fs::path& dir) {
  DatasetSequence s;
  s.name = folder_name(dir);
  if (has_images(dir)) {
    s.frames = dir;
  } else {
    for (const char* sub : {"img1", "JPEGImages"}) {
      if (has_images(dir / sub)) {
        s.frames = dir / sub;
        break;
      }
    }
  }
  if (s.frames.empty()) return std::nullopt;
  s.gt = first_file({s.frames / "gt.txt", dir / "gt.txt", dir / "gt" / "gt.txt"});
  if (!s.gt.empty()) s.gt_format = GroundTruthFormat::Mot;
  return s;
}

bool named(const fs::path& p, std::string_view name) {
  fs::path q = p;
  if (q.filename().empty()) q = q.parent_path();
  return fs::weakly_canonical(q).filename() == name;
}

fs::path parent_of(const fs::path& p) {
  fs::path q = p;
  if (q.filename().empty()) q = q.parent_path();
  return fs::weakly_canonical(q).parent_path();
}

DatasetInput root_of(DatasetLayout layout, std::vector<DatasetSequence> sequences) {
  DatasetInput in;
  in.layout = layout;
  in.root = true;
  in.sequences = std::move(sequences);
  return in;
}

DatasetInput single(DatasetSequence s) {
  DatasetInput in;
  in.layout = s.layout;
  in.sequences.push_back(std::move(s));
  return in;
}

template <class Make>
std::vector<DatasetSequence> each_with_images(const fs::path& dir, Make make) {
  std::vector<DatasetSequence> out;
  for (const auto& sub : subfolders(dir)) {
    if (has_images(sub)) out.push_back(make(sub));
  }
  return out;
}

/// The layout of a folder that is a sequence by itself, or nullopt.
std::optional<DatasetSequence> sequence_at(const fs::path& dir) {
  std::error_code ec;
  if (fs::is_regular_file(dir / "seqinfo.ini", ec)) return mot_sequence(dir);
  if (!has_images(dir)) return plain_sequence(dir);
  const fs::path parent = parent_of(dir);
  if (named(parent, "image_02")) return kitti_sequence(dir, parent.parent_path() / "label_02");
  if (named(parent, "480p") && named(parent.parent_path(), "JPEGImages"))
    return davis_sequence(dir, parent.parent_path().parent_path() / "Annotations" / "480p");
  return plain_sequence(dir);
}

}  // namespace

DatasetInput resolve_dataset(const fs::path& path) {
  std::error_code ec;
  if (path.empty() || !fs::exists(path, ec)) throw InputError(fmt::format("{}: no such file or folder", path.string()));
  if (!fs::is_directory(path, ec)) {
    DatasetSequence s;
    s.name = path.stem().string();
    s.frames = path;
    return single(std::move(s));
  }
  if (auto s = sequence_at(path)) return single(std::move(*s));

  // Roots, by the layout's own folder names.
  if (fs::is_directory(path / "sequences", ec) &&
      (fs::is_regular_file(path / "annotations.sqlite3", ec) || !subfolders(path / "sequences").empty())) {
    return root_of(DatasetLayout::Parse, each_with_images(path / "sequences", [](const fs::path& d) {
                     return frames_of(DatasetLayout::Parse, d);
                   }));
  }
  if (fs::is_directory(path / "image_02", ec)) {
    return root_of(DatasetLayout::Kitti, each_with_images(path / "image_02", [&](const fs::path& d) {
                     return kitti_sequence(d, path / "label_02");
                   }));
  }
  if (named(path, "image_02")) {
    const fs::path labels = parent_of(path) / "label_02";
    return root_of(DatasetLayout::Kitti,
                   each_with_images(path, [&](const fs::path& d) { return kitti_sequence(d, labels); }));
  }
  if (fs::is_directory(path / "JPEGImages" / "480p", ec)) {
    return root_of(DatasetLayout::Davis, each_with_images(path / "JPEGImages" / "480p", [&](const fs::path& d) {
                     return davis_sequence(d, path / "Annotations" / "480p");
                   }));
  }
  if (named(path, "480p") && named(parent_of(path), "JPEGImages")) {
    const fs::path annotations = parent_of(parent_of(path)) / "Annotations" / "480p";
    return root_of(DatasetLayout::Davis,
                   each_with_images(path, [&](const fs::path& d) { return davis_sequence(d, annotations); }));
  }
  // A folder of sequences of any layout (MOTChallenge's train/, a PARSE-style root of folders).
  std::vector<DatasetSequence> sequences;
  for (const auto& sub : subfolders(path)) {
    if (auto s = sequence_at(sub)) sequences.push_back(std::move(*s));
  }
  if (sequences.empty())
    throw InputError(fmt::format("{}: no frames here or in its subfolders (png, jpg, jpeg, ppm, pgm, bmp, tif, tiff)",
                                 path.string()));
  DatasetLayout layout = sequences.front().layout;
  for (const auto& s : sequences) {
    if (s.layout != layout) layout = DatasetLayout::Plain;
  }
  std::sort(sequences.begin(), sequences.end(), [](const DatasetSequence& a, const DatasetSequence& b) {
    return FrameSequence::natural_less(a.name, b.name);
  });
  return root_of(layout, std::move(sequences));
}

bool is_dataset_root_any(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) return false;
  try {
    return resolve_dataset(path).root;
  } catch (const InputError&) {
    return false;
  }
}

std::vector<BoxRecord> read_kitti_labels(const fs::path& file) {
  std::ifstream in = csv::open_for_reading(file);
  std::vector<BoxRecord> out;
  static const std::map<std::string, int, std::less<>> classes{
      {"Pedestrian", 1}, {"Person_sitting", 7}, {"Cyclist", 2}, {"Car", 3}, {"Van", 3}, {"Truck", 3}, {"Tram", 3}};
  csv::for_each_line(in, file, [&](std::string_view line, int) {
    if (line.empty()) return;
    std::istringstream fields{std::string(line)};
    std::vector<std::string> f;
    for (std::string w; fields >> w;) f.push_back(w);
    if (f.size() < 10)
      throw csv::LineError{fmt::format("{} fields, expected at least 10 (frame id type truncated occluded alpha "
                                       "left top right bottom ...)",
                                       f.size())};
    BoxRecord r;
    r.frame = csv::to_int(f[0], "frame") + 1;  // KITTI counts frames from 0
    if (r.frame < 1) throw csv::LineError{fmt::format("frame {} (KITTI frames count from 0)", r.frame - 1)};
    r.id = csv::to_int(f[1], "track id");
    const double l = csv::to_double(f[6], "left"), t = csv::to_double(f[7], "top");
    const double rt = csv::to_double(f[8], "right"), b = csv::to_double(f[9], "bottom");
    if (rt < l || b < t) throw csv::LineError{"right/bottom before left/top"};
    r.box = {l, t, rt - l, b - t};
    const auto c = classes.find(f[2]);
    r.object_class = c == classes.end() ? 8 : c->second;  // DontCare, Misc: distractors
    r.confidence = c == classes.end() ? 0.0 : 1.0;
    out.push_back(r);
  });
  return out;
}

std::vector<BoxRecord> read_davis_masks(const fs::path& folder) {
  const auto files = FrameSequence::list_images(folder);
  std::vector<BoxRecord> out;
  std::map<int, int> ids;  // packed BGR colour -> id, by first appearance
  for (std::size_t i = 0; i < files.size(); ++i) {
    const cv::Mat mask = cv::imread(files[i].string(), cv::IMREAD_COLOR);
    if (mask.empty()) throw InputError(fmt::format("{}: cannot read the annotation mask", files[i].string()));
    std::map<int, cv::Rect> boxes;  // colour -> [x0, y0, x1, y1] as a Rect of corners
    for (int y = 0; y < mask.rows; ++y) {
      const auto* p = mask.ptr<cv::Vec3b>(y);
      for (int x = 0; x < mask.cols; ++x) {
        const int key = p[x][0] | (p[x][1] << 8) | (p[x][2] << 16);
        if (key == 0) continue;
        auto [it, fresh] = boxes.try_emplace(key, cv::Rect(x, y, x, y));
        if (!fresh) {
          cv::Rect& r = it->second;
          r.x = std::min(r.x, x);
          r.y = std::min(r.y, y);
          r.width = std::max(r.width, x);
          r.height = std::max(r.height, y);
        }
      }
    }
    for (const auto& [key, r] : boxes) {
      const int id = ids.try_emplace(key, static_cast<int>(ids.size()) + 1).first->second;
      BoxRecord rec;
      rec.frame = static_cast<int>(i) + 1;
      rec.id = id;
      rec.box = cv::Rect2d(r.x, r.y, r.width - r.x + 1, r.height - r.y + 1);
      out.push_back(rec);
    }
  }
  std::sort(out.begin(), out.end(),
            [](const BoxRecord& a, const BoxRecord& b) { return std::tie(a.frame, a.id) < std::tie(b.frame, b.id); });
  return out;
}

std::vector<BoxRecord> read_sequence_ground_truth(const DatasetSequence& s) {
  switch (s.gt_format) {
    case GroundTruthFormat::None: return {};
    case GroundTruthFormat::Mot: return read_mot(s.gt);
    case GroundTruthFormat::KittiLabels: return read_kitti_labels(s.gt);
    case GroundTruthFormat::DavisMasks: return read_davis_masks(s.gt);
  }
  return {};
}

}  // namespace egotrack
