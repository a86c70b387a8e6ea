#pragma once
/// @file dataset_layout.hpp
/// Public datasets as they are downloaded: which layout a folder has, the sequences it holds,
/// and the ground truth the layout defines beside them. One place recognises every layout,
/// so `track`, `eval` and `report` read them alike:
///
/// | layout | a sequence | a root | ground truth |
/// |---|---|---|---|
/// | MOTChallenge | `SEQ/` with `seqinfo.ini` and `img1/000001.jpg` (frame rate, size from the ini) | a folder of such (`MOT17/train`) | `SEQ/gt/gt.txt` (consider flag, class) |
/// | KITTI tracking | `image_02/0000/000000.png` | `image_02/`, or the folder holding `image_02/` | `label_02/0000.txt` (DontCare: ignore region) |
/// | DAVIS | `JPEGImages/480p/SEQ/00000.jpg` | `JPEGImages/480p/`, or the DAVIS root | `Annotations/480p/SEQ/00000.png` masks, a box per object colour |
/// | PARSE-27k | `sequences/DIR/` frames | the folder with `sequences/` (and `annotations.sqlite3`) | not read (no track ids) |
/// | plain | a folder of frames (`gt.txt` beside them, or in it) | a folder of such folders | `gt.txt` |

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/enum_names.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// The dataset layouts recognised.
enum class DatasetLayout : std::uint8_t { Plain, Mot, Kitti, Davis, Parse };

template <>
struct EnumNames<DatasetLayout> {
  static constexpr std::string_view what = "dataset layout";
  static constexpr std::array<std::pair<DatasetLayout, std::string_view>, 5> names{
      {{DatasetLayout::Plain, "frames"},
       {DatasetLayout::Mot, "motchallenge"},
       {DatasetLayout::Kitti, "kitti"},
       {DatasetLayout::Davis, "davis"},
       {DatasetLayout::Parse, "parse-27k"}}};
};

/// How a layout's ground truth file is read.
enum class GroundTruthFormat : std::uint8_t { None, Mot, KittiLabels, DavisMasks };

/// One sequence of a dataset.
struct DatasetSequence {
  std::string name;                     ///< Output folder name (MOT: seqinfo's name; KITTI: "0000").
  DatasetLayout layout = DatasetLayout::Plain;
  std::filesystem::path frames;         ///< The folder of frames (or a video file).
  std::filesystem::path gt;             ///< Ground truth the layout defines; empty when none.
  GroundTruthFormat gt_format = GroundTruthFormat::None;
  double fps = 0.0;                     ///< From the layout (seqinfo.ini frameRate); 0 = unknown.
  cv::Size size{};                      ///< From the layout (imWidth x imHeight); empty = unknown.
  int length = 0;                       ///< From the layout (seqLength); 0 = unknown.
};

/// What a path holds: one sequence, or a dataset root of several (sorted by name, a stable
/// order for sharding).
struct DatasetInput {
  DatasetLayout layout = DatasetLayout::Plain;
  bool root = false;                     ///< Several sequences (possibly one).
  std::vector<DatasetSequence> sequences;
};

/// MOTChallenge's seqinfo.ini, [Sequence] section.
struct MotSeqInfo {
  std::string name;
  std::string im_dir = "img1";
  double frame_rate = 0.0;
  int length = 0;
  cv::Size size{};
  std::string im_ext = ".jpg";
};

/// Reads a seqinfo.ini. Throws InputError "<file>:<line>: <problem>" for a malformed line, a
/// missing [Sequence] section or key, or a value that is not a positive number.
[[nodiscard]] MotSeqInfo read_seqinfo(const std::filesystem::path& ini);

/// Recognises the layout of `path` (a folder or a video file) and lists its sequences.
/// Throws InputError naming the path when it does not exist, holds no frames in any layout,
/// or a layout's own file is malformed (seqinfo.ini).
[[nodiscard]] DatasetInput resolve_dataset(const std::filesystem::path& path);

/// Whether `path` is a root of several sequences in any layout (cheap; no ground truth read).
[[nodiscard]] bool is_dataset_root_any(const std::filesystem::path& path);

/// The sequence's ground truth as MOTChallenge rows (frames from 1): MOT gt.txt as is (flag 0
/// and other classes stay ignore regions for evaluate()); KITTI labels with frame + 1, class
/// 1 for Pedestrian, 7 for Person_sitting, 2 for Cyclist, 3 for cars, vans, trucks and trams,
/// and DontCare (and Misc) as ignore regions; DAVIS masks as one box per object colour, id =
/// the colour's rank. Empty when the sequence has none. Throws InputError naming the file.
[[nodiscard]] std::vector<BoxRecord> read_sequence_ground_truth(const DatasetSequence& sequence);

/// Reads a KITTI tracking label file (label_02/NNNN.txt) as read_sequence_ground_truth does.
[[nodiscard]] std::vector<BoxRecord> read_kitti_labels(const std::filesystem::path& file);
/// Reads DAVIS annotation masks (a folder of PNGs, one per frame in frame order).
[[nodiscard]] std::vector<BoxRecord> read_davis_masks(const std::filesystem::path& folder);

}  // namespace egotrack
