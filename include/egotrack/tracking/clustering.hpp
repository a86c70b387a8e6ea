#pragma once
/// @file clustering.hpp
/// Groups weighted particles into clusters: connected components of an occupancy grid
/// (amcl's pf_kdtree_cluster idea on a flat grid), with amcl-style statistics, and a box
/// grown over the connected support of the difference image so it matches the object.

#include <optional>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/tracking/config.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// Reusable clusterer: buffers are allocated for the first frame size and reused.
///
/// Per call: particles inside the frame are binned into `cell` x `cell` grid cells; a cell is
/// occupied when its weight reaches `min_cell_weight / N` of the total; 8-connected occupied
/// cells form a cluster (its particles give mass, weighted mean, covariance and velocity).
/// Clusters lighter than `min_mass` (share of the total weight) or with fewer than
/// `min_particles` particles are dropped. The core box is mean +- sqrt(3) sigma per axis (the
/// exact extent of a uniform spread); with `grow_box` it is replaced by the bounding box of
/// the pixels with I_d above the cluster's support threshold (support_threshold, lowered for
/// faint objects by support_relative) connected (across gaps of one pixel) to support
/// inside the core box, border rows and columns holding under 15 % of the fullest one's
/// support trimmed off (thin residue lines),
/// searched within the core box enlarged by twice its size (at least 32 px) on each side.
/// With `motion_region` and an evidence that keeps `current` and `warped_prev`, the cluster's
/// own shift is measured on its support (the integer shift near its particles' velocity that
/// best maps warped_prev onto current there, and clearly better than no shift), and the support
/// also takes the pixels that shift explains at least 1 / motion_ratio times better than the
/// scene, or better by motion_significance noise standard deviations (5x5 means, where the
/// scene's residual exceeds motion_contrast), anywhere in the frame: the interior of a body
/// moving as one piece, which the difference leaves dark. When the shift is at least half the
/// core box's width or height (a body that moved farther than half its size, at a step), a
/// pixel moves with it only where the shift's source also differs between the frames beyond
/// the noise: where the body was and no longer is, the source shows the still background.
/// Where the evidence carries a disparity (stereo), neighbouring grid cells and support pixels
/// join only across no depth step (`depth_split`), and a cluster's support is seeded only at
/// its own depth: walkers side by side, one behind the other, stay two.
/// Clusters whose measured shifts differ by more than 1 px never merge; a cluster with no shift
/// of its own where the previous frame shows a moving cluster's body (the band it uncovered)
/// joins that body, carried by its shift (`join_traces`);
/// where that support reaches the band along the frame border that the previous frame did
/// not see (`valid` is 0 there), the box is carried on to the frame edge. Clusters whose
/// support is the same blob are merged. Boxes larger than `max_box_area` of the frame are
/// dropped. Boxes follow types.hpp's convention (pixel centres at integers): the box of
/// pixels x0..x1 is (x0 - 0.5, ., x1 - x0 + 1, .). Output is sorted by mass, heaviest first.
class ParticleClusterer {
 public:
  /// Validates `config` (throws ConfigError naming the key).
  /// `step`: frames between the processed frames the evidence compares; the own-shift search
  /// reaches motion_search x step, at most kMaxShiftSearch (fresh particles do not know the
  /// velocity, and objects move `step` frames' worth).
  explicit ParticleClusterer(const ClusterConfig& config, int step = 1);
  /// Largest own-shift search radius, pixels: (2r+1)^2 shifts on up to 512 pixels per cluster.
  static constexpr int kMaxShiftSearch = 48;

  /// Clusters of `particles` (weights need not be normalised) in the frame of `evidence`
  /// (its diff is used for the frame size and for growing boxes; integral for `evidence`
  /// means). Throws InputError when evidence.diff is not a non-empty CV_32F image.
  [[nodiscard]] std::vector<Cluster> cluster(std::span<const Particle> particles, const MotionEvidence& evidence);

  /// As above, writing into `out` (its capacity is reused).
  void cluster(std::span<const Particle> particles, const MotionEvidence& evidence, std::vector<Cluster>& out);

  /// The camera's motion (prev -> cur) of the pair the next cluster() calls' evidence compares,
  /// or nullopt when unknown. At a step above 1 the own shift is then also searched around
  /// "still in the image" (p - warp(p) at the cluster's centre p): a camera that follows its
  /// subject keeps it in place while the scene moves by the step's whole pan, farther than the
  /// search around the fresh particles' velocity reaches (docs/tracking.md, "Big steps").
  void set_camera_motion(const std::optional<Warp>& warp) { camera_ = warp; }

  [[nodiscard]] const ClusterConfig& config() const { return config_; }

 private:
  struct Accum {
    double w = 0, wx = 0, wy = 0, wxx = 0, wxy = 0, wyy = 0, wvx = 0, wvy = 0;
    int n = 0;
    int root = -1;  // cluster this one was merged into (itself when not merged)
    cv::Rect support;  // bounding box of the grown support, empty when none
    cv::Point shift;   // own shift measured on the support (motion_region), when `moving`
    bool moving = false;
    cv::Rect window;   // where the support could grow (grow's search window)
    float threshold = 0;  // the support threshold it was grown with
    float disparity = 0;  // weighted median of its cells' disparities (depth_split), <= 0: unknown
  };
  void grow(int index, const cv::Rect& core, const MotionEvidence& evidence);
  /// samples_ = every k-th pixel of `box` with diff above `threshold` (row order, at most
  /// kMaxSamples); false (samples_ empty) when fewer than kMinSamples pixels are above it.
  bool sample_support(const cv::Rect& box, float threshold, const cv::Mat& diff);
  /// noise_floor_ and motion_significance's noise_margin_ on 5x5 residual sums, from the
  /// frame's median residual.
  void estimate_noise(const MotionEvidence& evidence);
  /// The cluster's own integer shift: minimises the mean |current(x) - warped_prev(x - d)| over
  /// its support pixels in `core` within motion_search of `guess`; false when none explains
  /// the support at least 1 / motion_ratio times better than no shift.
  bool measure_shift(const cv::Rect& core, float threshold, const MotionEvidence& evidence, cv::Point2d guess,
                     cv::Point& shift);
  /// Whether pixel (x, y) moves with shift_ (see the class), labelling its tile on first use.
  bool moving_at(int x, int y, const MotionEvidence& evidence);
  void label_tile(int tile, const MotionEvidence& evidence);
  /// The 5x5 sum of |current - warped_prev| around (x, y) (borders replicated).
  [[nodiscard]] float still_sum_at(int x, int y, const MotionEvidence& evidence) const;
  /// `box` carried across the band of invalid pixels to the frame edge on each side it touches.
  [[nodiscard]] cv::Rect extend_into_unseen_border(cv::Rect box, const cv::Mat& valid) const;
  /// How well `shift` explains the support samples of `c` (I_d above its threshold) against no
  /// shift: mean |current(x) - warped_prev(x - shift)| over mean |current(x) - warped_prev(x)|;
  /// `backward`: the previous frame showed a body there that has moved on by `shift`, i.e.
  /// |warped_prev(x) - current(x + shift)| instead. HUGE_VAL when it cannot be judged.
  double ratio_under(const Accum& c, cv::Point shift, bool backward, const MotionEvidence& evidence);
  int find_root(int i);
  /// Own shifts within 1 px of each other (a and b both measured one).
  static bool shifts_alike(const Accum& a, const Accum& b);
  /// Folds the lighter of the roots a and b (a != b) into the heavier.
  void join(int a, int b);
  cv::Rect trimmed_box(const std::vector<cv::Point>& pixels);
  /// Disparities at one depth (depth_split); true when either is unknown (<= 0) or depth is off.
  [[nodiscard]] bool same_depth(float a, float b) const;
  /// cell_disparity_ of the occupied cells (cell_label_ -2): the median disparity of the
  /// cell's pixels with I_d above kMinSupport, 0 where fewer than a few were measured.
  void measure_cell_disparities(const MotionEvidence& evidence);

  ClusterConfig config_;
  int search_ = 0;  // own-shift search radius: motion_search x step, capped
  int step_ = 1;    // frames between the processed frames
  std::optional<Warp> camera_;  // the pair's camera motion (set_camera_motion)
  cv::Size frame_;
  int grid_cols_ = 0, grid_rows_ = 0;
  std::vector<double> cell_weight_;
  std::vector<int> cell_count_;
  std::vector<int> cell_label_;
  std::vector<int> particle_cell_;
  bool use_depth_ = false;               // this call: depth_split on and the evidence has a disparity
  std::vector<float> cell_disparity_;    // per cell (use_depth_), 0 = unknown
  std::vector<float> depth_samples_;     // scratch for medians
  struct CellDepth {
    int label;
    float disparity;
    double weight;
  };
  std::vector<CellDepth> cell_depths_;   // scratch: the known cells of every cluster, for its median
  std::vector<int> stack_;
  std::vector<cv::Point> pixels_;  // support pixels of the cluster being grown
  std::vector<int> projection_;
  std::vector<Accum> accum_;
  std::vector<int> survivors_;
  std::vector<int> owner_;  // per pixel: stamp_ + cluster index once grown in this call
  // motion_region buffers, frame-sized, used through the window's ROI.
  std::vector<cv::Point> samples_;
  static constexpr int kTile = 32;
  cv::Mat residual_still_, residual_shift_, sum_still_, sum_shift_, moving_;
  cv::Point shift_;                // the shift moving_ is labelled for
  bool check_source_ = false;      // shift_ is the shift of a body that moved farther than its size
  int tiles_x_ = 0;
  std::vector<int> tile_stamp_;    // per tile: label_stamp_ once moving_ holds it for shift_
  int label_stamp_ = 0;
  float noise_margin_ = -1;        // motion_significance's margin on 5x5 sums this call (< 0: not yet)
  float noise_floor_ = 0;          // the mean 5x5 residual sum of sensor noise alone, this call
  float noise_sd_ = 0;             // motion_significance standard deviations of one such sum
  std::vector<std::uint8_t> noise_samples_;
  int stamp_ = 0;
};

/// One-shot helper: a fresh ParticleClusterer(config).cluster(particles, evidence).
[[nodiscard]] std::vector<Cluster> cluster_particles(std::span<const Particle> particles,
                                                     const MotionEvidence& evidence, const ClusterConfig& config);

}  // namespace egotrack
