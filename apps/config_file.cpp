#include "config_file.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "egotrack/core/error.hpp"

namespace egotrack::cli {
namespace {

// The struct the table describes; a new config struct becomes a member of AppConfig and one
// block of entries in build_table().
using Root = AppConfig;

// ---------------------------------------------------------------------------------------------
// Compile-time data-member count of an aggregate: the largest N for which T{x1, ..., xN}
// compiles with x convertible to anything. Lets a test prove every field is in the table
// (a struct that gains a member no longer matches its section's entry count). Members of a
// type with a converting constructor template (std::optional, std::any) would stop the count
// early, which the test reports as a mismatch too.
struct AnyField {
  template <class T>
  operator T() const;  // NOLINT: implicit on purpose; only used in unevaluated contexts
};

template <class T, std::size_t... I>
constexpr bool brace_initializable(std::index_sequence<I...> /*unused*/) {
  return requires { T{(static_cast<void>(I), AnyField{})...}; };
}

template <class T, std::size_t N = 0>
constexpr std::size_t field_count() {
  static_assert(std::is_aggregate_v<T>, "config structs must be aggregates");
  if constexpr (N < 64 && brace_initializable<T>(std::make_index_sequence<N + 1>{})) {
    return field_count<T, N + 1>();
  } else {
    return N;
  }
}

// ---------------------------------------------------------------------------------------------
// Scalar text <-> value, strictly: "12abc" is not an integer, "2.5" is not an int.

std::string_view strip_plus(std::string_view s) { return (!s.empty() && s.front() == '+') ? s.substr(1) : s; }

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return out;
}

template <class I>
std::optional<I> parse_integer(std::string_view s) {
  s = strip_plus(s);
  I value{};
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || ec != std::errc{} || ptr != s.data() + s.size()) return std::nullopt;
  return value;
}

std::optional<double> parse_number(std::string_view text) {
  const std::string s = lower(text);
  if (s == ".inf" || s == "+.inf") return HUGE_VAL;
  if (s == "-.inf") return -HUGE_VAL;
  if (s == ".nan") return std::nan("");
  const std::string_view v = strip_plus(s);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), value);
  if (v.empty() || ec != std::errc{} || ptr != v.data() + v.size()) return std::nullopt;
  return value;
}

// Shortest text that reads back to the same double; always with a '.' so that YAML 1.1
// readers (PyYAML) also take it for a float.
std::string dump_number(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".") == std::string::npos) {
    const auto e = s.find_first_of("eE");
    s.insert(e == std::string::npos ? s.size() : e, ".0");
  }
  return s;
}

std::string quote(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) {
    switch (ch) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          out += fmt::format("\\x{:02x}", static_cast<unsigned char>(ch));
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

// A Codec<T> knows how a value of type T is written and read:
//   kind, expected (for messages), dump(v), parse(node) -> optional (nullopt = wrong type),
//   choices() (enum names; empty otherwise).
template <class T>
struct Codec;

template <class I, ValueKind K>
struct IntegerCodec {
  static constexpr ValueKind kind = K;
  static constexpr std::string_view expected = K == ValueKind::Unsigned ? "a non-negative integer" : "an integer";
  static std::string dump(I v) { return fmt::format("{}", v); }
  static std::optional<I> parse(const YAML::Node& n) {
    return n.IsScalar() ? parse_integer<I>(n.Scalar()) : std::nullopt;
  }
  static std::vector<std::string> choices() { return {}; }
};
template <>
struct Codec<int> : IntegerCodec<int, ValueKind::Integer> {};
template <>
struct Codec<unsigned> : IntegerCodec<unsigned, ValueKind::Unsigned> {};

template <>
struct Codec<double> {
  static constexpr ValueKind kind = ValueKind::Number;
  static constexpr std::string_view expected = "a number";
  static std::string dump(double v) { return dump_number(v); }
  static std::optional<double> parse(const YAML::Node& n) {
    return n.IsScalar() ? parse_number(n.Scalar()) : std::nullopt;
  }
  static std::vector<std::string> choices() { return {}; }
};

template <>
struct Codec<bool> {
  static constexpr ValueKind kind = ValueKind::Boolean;
  static constexpr std::string_view expected = "true or false";
  static std::string dump(bool v) { return v ? "true" : "false"; }
  static std::optional<bool> parse(const YAML::Node& n) {
    if (!n.IsScalar()) return std::nullopt;
    const std::string s = lower(n.Scalar());
    if (s == "true" || s == "yes" || s == "on") return true;
    if (s == "false" || s == "no" || s == "off") return false;
    return std::nullopt;
  }
  static std::vector<std::string> choices() { return {}; }
};

template <>
struct Codec<std::string> {
  static constexpr ValueKind kind = ValueKind::Text;
  static constexpr std::string_view expected = "a string";
  static std::string dump(const std::string& v) { return quote(v); }
  static std::optional<std::string> parse(const YAML::Node& n) {
    return n.IsScalar() ? std::optional<std::string>(n.Scalar()) : std::nullopt;
  }
  static std::vector<std::string> choices() { return {}; }
};

template <class E>
struct Codec<std::vector<E>> {
  static constexpr ValueKind kind = ValueKind::IntegerList;
  static_assert(std::is_same_v<E, int>, "add a ValueKind for lists of other types");
  static constexpr std::string_view expected = "a list of integers, e.g. [1, 2]";
  static std::string dump(const std::vector<E>& v) {
    std::string out = "[";
    for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + Codec<E>::dump(v[i]);
    return out + "]";
  }
  static std::optional<std::vector<E>> parse(const YAML::Node& n) {
    if (!n.IsSequence()) return std::nullopt;
    std::vector<E> out;
    for (const auto& item : n) {
      auto v = Codec<E>::parse(item);
      if (!v) return std::nullopt;
      out.push_back(*v);
    }
    return out;
  }
  static std::vector<std::string> choices() { return {}; }
};

// Enums go by their command-line names; parsing goes through config.hpp's parse_* so the
// names have one definition. Values lists every enumerator (for the documented choices).
template <class E, const auto& Values, E (*Parse)(std::string_view)>
struct EnumCodec {
  static constexpr ValueKind kind = ValueKind::Choice;
  static constexpr std::string_view expected = "one of the names listed for it";
  static std::string dump(E v) { return std::string(to_string(v)); }
  static std::optional<E> parse(const YAML::Node& n) {
    if (!n.IsScalar()) return std::nullopt;
    try {
      return Parse(n.Scalar());
    } catch (const ConfigError&) {
      return std::nullopt;
    }
  }
  static std::vector<std::string> choices() {
    std::vector<std::string> out;
    for (const E v : Values) out.emplace_back(to_string(v));
    return out;
  }
};

constexpr std::array kFeatureKinds{FeatureKind::Klt, FeatureKind::Orb, FeatureKind::Sift};
constexpr std::array kEstimatorKinds{EstimatorKind::TwoPass, EstimatorKind::ThreeBest, EstimatorKind::Ransac,
                                     EstimatorKind::FourierMellin, EstimatorKind::Epipolar};
constexpr std::array kWarpModels{WarpModelKind::Affine, WarpModelKind::Bilinear, WarpModelKind::PseudoPerspective,
                                 WarpModelKind::Homography, WarpModelKind::Similarity};
constexpr std::array kEdgeMaskSources{EdgeMaskSource::Frame, EdgeMaskSource::Threshold};
constexpr std::array kColorMaps{ColorMapKind::Turbo, ColorMapKind::Inferno, ColorMapKind::Viridis, ColorMapKind::Magma,
                                ColorMapKind::Plasma, ColorMapKind::Jet, ColorMapKind::Hot, ColorMapKind::Bone};

template <>
struct Codec<FeatureKind> : EnumCodec<FeatureKind, kFeatureKinds, parse_feature_kind> {};
template <>
struct Codec<EstimatorKind> : EnumCodec<EstimatorKind, kEstimatorKinds, parse_estimator_kind> {};
template <>
struct Codec<WarpModelKind> : EnumCodec<WarpModelKind, kWarpModels, parse_warp_model> {};
template <>
struct Codec<EdgeMaskSource> : EnumCodec<EdgeMaskSource, kEdgeMaskSources, parse_edge_mask_source> {};
template <>
struct Codec<ColorMapKind> : EnumCodec<ColorMapKind, kColorMaps, parse_color_map> {};
constexpr std::array kFlowMethods{FlowMethod::DisUltrafast, FlowMethod::DisFast, FlowMethod::DisMedium,
                                  FlowMethod::Farneback};
template <>
struct Codec<FlowMethod> : EnumCodec<FlowMethod, kFlowMethods, parse_flow_method> {};

// ---------------------------------------------------------------------------------------------
// The table.

struct Entry {
  ConfigKey info;
  std::string expected;
  std::function<std::string(const Root&)> dump;
  std::function<bool(Root&, const YAML::Node&)> load;  // false: the node has the wrong type
};

template <class Get>
Entry make_key(std::string key, std::string doc, Get get) {
  using T = std::remove_cvref_t<decltype(get(std::declval<Root&>()))>;
  Entry e;
  e.info = ConfigKey{std::move(key), std::move(doc), Codec<T>::kind, Codec<T>::choices()};
  e.expected = std::string(Codec<T>::expected);
  if (!e.info.choices.empty()) {
    e.expected = "one of ";
    for (std::size_t i = 0; i < e.info.choices.size(); ++i) e.expected += (i ? ", " : "") + e.info.choices[i];
  }
  e.dump = [get](const Root& c) { return Codec<T>::dump(get(c)); };
  e.load = [get](Root& c, const YAML::Node& n) {
    auto v = Codec<T>::parse(n);
    if (!v) return false;
    get(c) = std::move(*v);
    return true;
  };
  return e;
}

template <class Get>
ConfigSection make_section(std::string key, std::string doc, Get get) {
  using T = std::remove_cvref_t<decltype(get(std::declval<Root&>()))>;
  return ConfigSection{std::move(key), std::move(doc), field_count<T>()};
}

// The key is the stringified member path, so a key cannot read or write another field than
// the one it names.
#define EGOTRACK_KEY(path, doc) make_key(#path, doc, [](auto& c) -> auto& { return c.path; })
#define EGOTRACK_SECTION(path, doc) make_section(#path, doc, [](auto& c) -> auto& { return c.path; })

struct Table {
  std::vector<Entry> entries;
  std::vector<ConfigKey> keys;  // entries[i].info, for the public view
  std::vector<ConfigSection> sections;
  std::map<std::string, std::size_t, std::less<>> key_index;
  std::map<std::string, std::size_t, std::less<>> section_index;

  void add(Entry e) { entries.push_back(std::move(e)); }
  void add(ConfigSection s) { sections.push_back(std::move(s)); }

  [[nodiscard]] const Entry* find_key(std::string_view key) const {
    auto it = key_index.find(key);
    return it == key_index.end() ? nullptr : &entries[it->second];
  }
  [[nodiscard]] const ConfigSection* find_section(std::string_view key) const {
    auto it = section_index.find(key);
    return it == section_index.end() ? nullptr : &sections[it->second];
  }
};

Table build_table() {
  Table t;
  // AppConfig's TrackerConfig base counts as one member of AppConfig; its members are the
  // top-level keys.
  t.add(ConfigSection{"", "egotrack configuration.", field_count<TrackerConfig>() + field_count<Root>() - 1});

  // One block per config struct; a new struct is one more block.
  t.add(EGOTRACK_SECTION(ego, "Ego-motion estimation: correspondences and the warp fitted to them."));
  t.add(EGOTRACK_KEY(ego.kind, "Ego-motion estimator: two-pass and three-best are seed 001's, fourier-mellin seed 000's, ransac the baseline."));
  t.add(EGOTRACK_KEY(ego.model, "Warp model (affine, bilinear, pseudo-perspective: seed 001 Eq. 1-3)."));

  t.add(EGOTRACK_SECTION(ego.features, "Correspondence extraction (KLT tracking or descriptor matching)."));
  t.add(EGOTRACK_KEY(ego.features.kind, "Where correspondences come from: KLT corners + pyramidal LK, ORB or SIFT matching."));
  t.add(EGOTRACK_KEY(ego.features.max_features, "Corners (KLT) or keypoints (ORB/SIFT) per frame."));
  t.add(EGOTRACK_KEY(ego.features.quality_level, "goodFeaturesToTrack quality level, in (0, 1)."));
  t.add(EGOTRACK_KEY(ego.features.min_distance, "Minimum corner spacing, pixels."));
  t.add(EGOTRACK_KEY(ego.features.klt_window, "Lucas-Kanade window side, pixels (odd)."));
  t.add(EGOTRACK_KEY(ego.features.klt_levels, "Pyramid levels above the base image."));
  t.add(EGOTRACK_KEY(ego.features.max_fb_error, "Forward-backward LK check: drop tracks that err more, pixels."));
  t.add(EGOTRACK_KEY(ego.features.detect_level, "Pyramid level goodFeaturesToTrack runs on (0 = full resolution, 1 = half); at most klt_levels."));
  t.add(EGOTRACK_KEY(ego.features.klt_iterations, "Lucas-Kanade iterations per pyramid level."));
  t.add(EGOTRACK_KEY(ego.features.grid, "Spread KLT corners over a grid x grid partition (each cell takes at most max_features / grid^2 first); 0 = off."));
  t.add(EGOTRACK_KEY(ego.features.ratio, "Lowe ratio test for SIFT matching."));
  t.add(EGOTRACK_KEY(ego.features.min_correspondences, "Fewer correspondences than this: the ego-motion is not ok."));

  t.add(EGOTRACK_SECTION(ego.two_pass, "Jung-Sukhatme two-pass (iterated) least squares (seed 001, 3.1.3)."));
  t.add(EGOTRACK_KEY(ego.two_pass.epsilon, "Inlier threshold |f(t+1) - T0(f(t))| < epsilon, pixels; the cap when robust_epsilon is on."));
  t.add(EGOTRACK_KEY(ego.two_pass.robust_epsilon, "Per-pass threshold median(r) + mad_factor * 1.4826 * MAD(r) over the residuals, clamped to [epsilon_min, epsilon]."));
  t.add(EGOTRACK_KEY(ego.two_pass.mad_factor, "Multiple of the robust residual spread used as the threshold."));
  t.add(EGOTRACK_KEY(ego.two_pass.epsilon_min, "Lower bound of the robust threshold, pixels."));
  t.add(EGOTRACK_KEY(ego.two_pass.max_passes, "Iterate until the inlier set stops changing, at most this many passes (>= 2)."));
  t.add(EGOTRACK_KEY(ego.two_pass.trim, "Share of correspondences with the smallest residuals kept by each trimmed (LTS) refit before thresholding."));
  t.add(EGOTRACK_KEY(ego.two_pass.trim_passes, "Trimmed refits before the Jung-Sukhatme passes (0 = plain two-pass)."));

  t.add(EGOTRACK_SECTION(ego.three_best, "Closed-form affine from the three best matches (seed 001, 3.1.4)."));
  t.add(EGOTRACK_KEY(ego.three_best.min_triangle_area, "Reject triples whose triangle is smaller than this share of the frame area."));
  t.add(EGOTRACK_KEY(ego.three_best.candidates, "Top-ranked matches searched for a well-spread triple."));

  t.add(EGOTRACK_SECTION(ego.ransac, "OpenCV's RANSAC fit (estimateAffine2D / findHomography), the baseline."));
  t.add(EGOTRACK_KEY(ego.ransac.threshold, "Reprojection threshold, pixels."));
  t.add(EGOTRACK_KEY(ego.ransac.max_iters, "Maximum RANSAC iterations."));
  t.add(EGOTRACK_KEY(ego.ransac.confidence, "RANSAC confidence, in (0, 1)."));

  t.add(EGOTRACK_SECTION(ego.fourier_mellin, "Fourier-Mellin similarity registration (seed 000, 3.I)."));
  t.add(EGOTRACK_KEY(ego.fourier_mellin.min_peak, "Phase-correlation response below this: the ego-motion is not ok."));
  t.add(EGOTRACK_KEY(ego.fourier_mellin.log_polar_size, "Side of the log-polar image, pixels."));
  t.add(EGOTRACK_KEY(ego.fourier_mellin.high_pass, "Exponent of the Reddy-Chatterji high-pass emphasis (1 - X)(2 - X) on the Fourier magnitudes; 0 = off."));
  t.add(EGOTRACK_KEY(ego.fourier_mellin.polar_whitening, "Exponent w of the cross-power normalisation C / |C|^w in the log-polar correlation (1 = phase correlation, 0 = cross-correlation)."));
  t.add(EGOTRACK_KEY(ego.fourier_mellin.max_work_width, "Wider frames are registered on a copy downscaled by an integer factor (0 = always full resolution)."));
  t.add(EGOTRACK_KEY(ego.fourier_mellin.resolve_180, "Also try rotation + 180 degrees and keep the stronger translation peak."));
  t.add(EGOTRACK_KEY(ego.fourier_mellin.candidates, "Rotation-scale peaks tried; the candidate that aligns most of the frame wins."));
  t.add(EGOTRACK_KEY(ego.fourier_mellin.refine_passes, "Refinement passes: patch-grid phase correlation, robust similarity fit to the shifts (0 = off)."));
  t.add(EGOTRACK_KEY(ego.fourier_mellin.refine_grid, "Patches per side of the refinement grid."));
  t.add(EGOTRACK_KEY(ego.fourier_mellin.min_texture, "Grey-level standard deviation below which a frame is too uniform to register."));

  t.add(EGOTRACK_SECTION(ego.epipolar, "Seed 003's epipolar background split: Harris corners + descriptors, F, split by epipolar distance."));
  t.add(EGOTRACK_KEY(ego.epipolar.descriptor, "Descriptor of the Harris corners (klt is not a descriptor)."));
  t.add(EGOTRACK_KEY(ego.epipolar.max_corners, "Harris corners per frame."));
  t.add(EGOTRACK_KEY(ego.epipolar.harris_quality, "Corner response threshold relative to the strongest."));
  t.add(EGOTRACK_KEY(ego.epipolar.harris_k, "Harris detector free parameter."));
  t.add(EGOTRACK_KEY(ego.epipolar.min_distance, "Minimum corner spacing, pixels."));
  t.add(EGOTRACK_KEY(ego.epipolar.ratio, "Lowe ratio test on the two nearest descriptors."));
  t.add(EGOTRACK_KEY(ego.epipolar.descriptor_size, "Keypoint size given to the descriptor, pixels; 0 = the descriptor's default (SIFT 4, ORB 31)."));
  t.add(EGOTRACK_KEY(ego.epipolar.threshold, "Epipolar distance above which a feature is foreground, pixels."));
  t.add(EGOTRACK_KEY(ego.epipolar.prior_threshold, "Threshold of the first split when F comes from the IMU, pixels; steps down to threshold over the iterations."));
  t.add(EGOTRACK_KEY(ego.epipolar.iterations, "Split / eight-point refit rounds (seed 003: three suffice)."));
  t.add(EGOTRACK_KEY(ego.epipolar.robust_refit, "Each refit drops the background's outliers by least median of squares before the eight-point fit (false = seed 003's plain fit)."));
  t.add(EGOTRACK_KEY(ego.epipolar.ransac_confidence, "RANSAC confidence for F (without IMU, and the final outlier removal)."));
  t.add(EGOTRACK_KEY(ego.epipolar.ransac_threshold, "Inlier threshold of RANSAC F without IMU and of the final outlier removal, pixels."));
  t.add(EGOTRACK_KEY(ego.epipolar.min_background, "Fewer background features: the ego-motion is not ok."));
  t.add(EGOTRACK_KEY(ego.epipolar.static_rotation_deg, "Static-camera branch when the IMU rotation is below this, degrees (and the translation below static_translation)."));
  t.add(EGOTRACK_KEY(ego.epipolar.static_translation, "Static-camera branch: IMU translation below this, metres."));
  t.add(EGOTRACK_KEY(ego.epipolar.static_displacement, "Static camera: features that moved more than this are foreground, pixels."));
  t.add(EGOTRACK_KEY(ego.epipolar.robust_warp, "Fit the warp on the background features with RANSAC (ransac.threshold) instead of least squares."));
  t.add(EGOTRACK_KEY(ego.epipolar.refine_window, "Sub-pixel Lucas-Kanade refinement of each match: window side, pixels (0 = off)."));
  t.add(EGOTRACK_KEY(ego.epipolar.refine_max_shift, "Drop a match that refinement moves farther than this, pixels."));

  t.add(EGOTRACK_SECTION(compensation, "Ego-motion-compensated difference image (the motion evidence)."));
  t.add(EGOTRACK_KEY(compensation.margin, "Shrink the valid region R by this many pixels."));
  t.add(EGOTRACK_KEY(compensation.blur, "Gaussian blur kernel side applied before differencing (0 = off)."));
  t.add(EGOTRACK_KEY(compensation.noise_floor, "Differences below this (in [0, 1]) are set to 0."));
  t.add(EGOTRACK_KEY(compensation.gradient_suppression, "Damp differences at strong gradients of the warped frame: d * g0 / (g0 + |grad|) with g0 this value (0 = off)."));
  t.add(EGOTRACK_KEY(compensation.keep_raw_diff, "Also compute the uncompensated difference (for panels)."));

  t.add(EGOTRACK_SECTION(filter, "Adaptive particle filter (seed 001 Eq. 7-9, KLD-sampling after Fox 2003)."));
  t.add(EGOTRACK_KEY(filter.n_min, "KLD lower bound on the particle count."));
  t.add(EGOTRACK_KEY(filter.n_max, "KLD upper bound on the particle count."));
  t.add(EGOTRACK_KEY(filter.kld_epsilon, "KLD error bound epsilon."));
  t.add(EGOTRACK_KEY(filter.kld_delta, "KLD: the bound holds with probability 1 - delta."));
  t.add(EGOTRACK_KEY(filter.bin_size, "KLD histogram bin side for position, pixels."));
  t.add(EGOTRACK_KEY(filter.bin_velocity, "KLD histogram bin side for velocity, pixels/frame."));
  t.add(EGOTRACK_KEY(filter.window, "Side m of the likelihood window of Eq. 9, pixels (odd)."));
  t.add(EGOTRACK_KEY(filter.likelihood_floor, "Added to every window mean, so no weight is 0."));
  t.add(EGOTRACK_KEY(filter.likelihood_power, "Weight = (mean + floor)^power; sharpens Eq. 9."));
  t.add(EGOTRACK_KEY(filter.position_noise, "Std of the position noise of Eq. 8, pixels."));
  t.add(EGOTRACK_KEY(filter.velocity_noise, "Std of the velocity random walk, pixels/frame."));
  t.add(EGOTRACK_KEY(filter.velocity_damping, "v(t+1) = damping * v(t) + noise."));
  t.add(EGOTRACK_KEY(filter.inject_evidence, "Share of each generation drawn fresh from the difference image."));
  t.add(EGOTRACK_KEY(filter.inject_uniform, "Share of each generation drawn uniformly over the frame."));
  t.add(EGOTRACK_KEY(filter.mode_balance, "Rescale each mode of mass M to M^mode_balance before resampling (1 = plain weights, 0 = equal modes)."));
  t.add(EGOTRACK_KEY(filter.seed, "Random seed; the same seed gives the same particles."));
  t.add(EGOTRACK_KEY(filter.chunk, "Particles per random stream (fixed, so results do not depend on threads)."));

  t.add(EGOTRACK_SECTION(cluster, "Clustering of particles into object boxes."));
  t.add(EGOTRACK_KEY(cluster.cell, "Occupancy grid cell, pixels."));
  t.add(EGOTRACK_KEY(cluster.min_mass, "Drop clusters lighter than this share of the total weight."));
  t.add(EGOTRACK_KEY(cluster.min_particles, "Drop clusters with fewer particles than this."));
  t.add(EGOTRACK_KEY(cluster.min_cell_weight, "A grid cell is occupied when its weight reaches this multiple of the mean particle weight (1/N)."));
  t.add(EGOTRACK_KEY(cluster.grow_box, "Grow the box over the connected support of the difference image near the cluster."));
  t.add(EGOTRACK_KEY(cluster.support_threshold, "Difference above this counts as support when growing the box."));
  t.add(EGOTRACK_KEY(cluster.support_relative, "Per cluster, support above min(support_threshold, max(this * mean difference in the core box, 0.02)); 0 = fixed."));
  t.add(EGOTRACK_KEY(cluster.max_box_area, "Drop boxes larger than this share of the frame."));

  t.add(EGOTRACK_SECTION(tracks, "Track management: association, confirmation, smoothing."));
  t.add(EGOTRACK_KEY(tracks.gate, "Maximum centre distance for association, pixels."));
  t.add(EGOTRACK_KEY(tracks.min_iou_gate, "Also accept an association when IoU exceeds this (0 = unused)."));
  t.add(EGOTRACK_KEY(tracks.confirm_hits, "Hits that turn a tentative track into a confirmed one."));
  t.add(EGOTRACK_KEY(tracks.max_misses, "Misses that end a track."));
  t.add(EGOTRACK_KEY(tracks.box_smoothing, "Exponential smoothing of the box (0 = none, towards 1 = frozen)."));
  t.add(EGOTRACK_KEY(tracks.trail_length, "Centres kept for drawing the trail."));
  t.add(EGOTRACK_KEY(tracks.min_own_speed, "Confirm a track only when it moves on its own (ego-motion removed) at this many pixels/frame; 0 = off."));

  t.add(EGOTRACK_KEY(exclude_tracked, "Take no ego-motion features inside the confirmed tracks of the previous frame."));
  t.add(EGOTRACK_KEY(exclude_margin, "Grow each excluded track box by this share of its size on every side."));
  t.add(EGOTRACK_KEY(threads, "Worker threads; 0 = all cores. Results do not depend on it."));

  t.add(EGOTRACK_SECTION(detection, "Seed 000's threshold detection (3.II) over the compensated difference: threshold, edge mask, morphology, blobs."));
  t.add(EGOTRACK_KEY(detection.threshold, "Foreground is I_d > max(threshold, noise_factor * quantile of I_d over R)."));
  t.add(EGOTRACK_KEY(detection.quantile, "Quantile of I_d over R that sets the noise level (read from a histogram)."));
  t.add(EGOTRACK_KEY(detection.noise_factor, "Multiple of that quantile a foreground pixel must exceed."));
  t.add(EGOTRACK_KEY(detection.shift_tolerance, "A pixel is unexplained when no shift of up to this many pixels (0-1) explains it, cur vs warped prev both ways; 0 = gate off."));
  t.add(EGOTRACK_KEY(detection.gate_min_share, "Blobs with fewer unexplained pixels than this share of their pixels are dropped (misregistration residue)."));
  t.add(EGOTRACK_KEY(detection.gate_blur, "Gaussian blur side applied to the current frame before that gate; must match compensation.blur (0 = none)."));
  t.add(EGOTRACK_KEY(detection.edge_mask, "Mask out straight edges (registration errors)."));
  t.add(EGOTRACK_KEY(detection.edge_source, "Where straight edges are found: Canny on the frame, or the thresholded difference (seed 000's literal variant)."));
  t.add(EGOTRACK_KEY(detection.canny_low, "Canny hysteresis low threshold, grey levels."));
  t.add(EGOTRACK_KEY(detection.canny_high, "Canny hysteresis high threshold, grey levels."));
  t.add(EGOTRACK_KEY(detection.edge_aspect, "A segment whose oriented rectangle has long / short side at least this is a straight edge."));
  t.add(EGOTRACK_KEY(detection.edge_min_length, "Segments whose oriented rectangle is shorter than this are kept, pixels."));
  t.add(EGOTRACK_KEY(detection.edge_band, "Half-width added around a straight edge's rectangle, pixels."));
  t.add(EGOTRACK_KEY(detection.close_size, "Side of the closing that joins broken lines (0 = off)."));
  t.add(EGOTRACK_KEY(detection.open_size, "Side of the opening after it that drops speckle (0 = off)."));
  t.add(EGOTRACK_KEY(detection.cluster_distance, "Foreground pixels closer than this end up in one blob, pixels."));
  t.add(EGOTRACK_KEY(detection.min_pixels, "Blobs with fewer foreground pixels are dropped."));
  t.add(EGOTRACK_KEY(detection.min_box_side, "Boxes narrower or lower than this are dropped, pixels."));
  t.add(EGOTRACK_KEY(detection.min_fill, "Boxes whose foreground share is below this are dropped."));
  t.add(EGOTRACK_KEY(detection.max_box_area, "Boxes larger than this share of the frame are dropped."));

  t.add(EGOTRACK_SECTION(render, "Overlay video / PNG renderer; sizes are output pixels."));
  t.add(EGOTRACK_KEY(render.panels, "Three labelled panels side by side (raw difference, compensated difference, particles); false: the overlay alone."));
  t.add(EGOTRACK_KEY(render.scale, "Scale of the frame before drawing; 0 = automatic (see upscale_below, downscale_above)."));
  t.add(EGOTRACK_KEY(render.upscale_below, "Automatic scale: frames narrower than this are doubled."));
  t.add(EGOTRACK_KEY(render.downscale_above, "Automatic scale: wider frames are halved until they fit (0 = never)."));
  t.add(EGOTRACK_KEY(render.particle_radius, "Particle dot radius, output pixels (0 = one pixel)."));
  t.add(EGOTRACK_KEY(render.max_particles, "Draw at most this many particles (an even subsample beyond)."));
  t.add(EGOTRACK_KEY(render.particle_colormap, "Colour map of particle weights, low to high."));
  t.add(EGOTRACK_KEY(render.diff_colormap, "Colour map of the difference panels."));
  t.add(EGOTRACK_KEY(render.diff_display_max, "Differences at or above this get the top colour."));
  t.add(EGOTRACK_KEY(render.weight_decades, "Weights are coloured on a log scale spanning this many decades below the largest."));
  t.add(EGOTRACK_KEY(render.frame_brightness, "Multiplier on the frame under the overlay, so dots stand out."));
  t.add(EGOTRACK_KEY(render.trail_length, "Recent track centres drawn as a trail (0 = none)."));
  t.add(EGOTRACK_KEY(render.font_scale, "cv::putText scale for a 640-pixel-wide panel; grows with width."));
  t.add(EGOTRACK_KEY(render.draw_tentative, "Also draw tentative tracks (thin, grey, no id label)."));
  t.add(EGOTRACK_KEY(render.draw_clusters, "Draw each cluster's 2-sigma covariance ellipse."));

  t.add(EGOTRACK_SECTION(eval, "Scoring against ground truth (docs/evaluation.md has every definition)."));
  t.add(EGOTRACK_KEY(eval.iou, "Match when IoU >= iou (precision/recall, CLEAR MOT, IDF1)."));
  t.add(EGOTRACK_KEY(eval.omega_b, "Seed 000 true positive: overlap > omega_b of the detection's area..."));
  t.add(EGOTRACK_KEY(eval.omega_g, "... and > omega_g of the ground-truth box's area."));
  t.add(EGOTRACK_KEY(eval.classes, "Ground-truth classes scored (MOTChallenge column 8; 1 = pedestrian); others are ignore regions."));

  t.add(EGOTRACK_SECTION(stereo, "Seed 002's stereo-motion fusion: SGBM disparity, mixed flow, visual odometry, residual flow (docs/stereo.md)."));
  t.add(EGOTRACK_KEY(stereo.num_disparities, "SGBM disparity search range, pixels (rounded up to a multiple of 16)."));
  t.add(EGOTRACK_KEY(stereo.block_size, "SGBM matching block side, pixels (odd)."));
  t.add(EGOTRACK_KEY(stereo.uniqueness, "SGBM uniqueness ratio, percent."));
  t.add(EGOTRACK_KEY(stereo.speckle_window, "SGBM speckle filter region size (0 = off)."));
  t.add(EGOTRACK_KEY(stereo.speckle_range, "SGBM speckle filter disparity range."));
  t.add(EGOTRACK_KEY(stereo.disp12_max_diff, "SGBM left-right check tolerance, pixels (-1 = off)."));
  t.add(EGOTRACK_KEY(stereo.three_way, "SGBM MODE_SGBM_3WAY (else MODE_SGBM)."));
  t.add(EGOTRACK_KEY(stereo.min_disparity, "Disparities below this are invalid, pixels."));
  t.add(EGOTRACK_KEY(stereo.flow, "Mixed flow between consecutive left frames: DIS (preset) or Farneback."));
  t.add(EGOTRACK_KEY(stereo.compensated_flow, "Dense flow against the previous frame warped by the ego flow (the residual directly), odometry on LK tracks; false: seed 002's mixed flow first."));
  t.add(EGOTRACK_KEY(stereo.vo_corners, "Harris corners detected for the visual odometry."));
  t.add(EGOTRACK_KEY(stereo.vo_quality, "goodFeaturesToTrack quality level of those corners."));
  t.add(EGOTRACK_KEY(stereo.vo_min_distance, "Minimum corner spacing, pixels."));
  t.add(EGOTRACK_KEY(stereo.vo_klt_window, "compensated_flow: Lucas-Kanade window side, pixels."));
  t.add(EGOTRACK_KEY(stereo.vo_klt_levels, "compensated_flow: Lucas-Kanade pyramid levels above the base."));
  t.add(EGOTRACK_KEY(stereo.vo_max_fb_error, "compensated_flow: forward-backward Lucas-Kanade check, pixels."));
  t.add(EGOTRACK_KEY(stereo.vo_ground_only, "Use only corners on the ground plane (seed 002's height constraint, Eq. 8)."));
  t.add(EGOTRACK_KEY(stereo.vo_ground_seed, "Draw the RANSAC samples from ground points only (when at least 6), inliers counted over all corners."));
  t.add(EGOTRACK_KEY(stereo.camera_height, "Camera height above the ground, metres (ground points)."));
  t.add(EGOTRACK_KEY(stereo.camera_tilt_deg, "Downward tilt of the optical axis, degrees (ground points)."));
  t.add(EGOTRACK_KEY(stereo.ground_tolerance, "Height band of ground points, metres (ground points)."));
  t.add(EGOTRACK_KEY(stereo.vo_discrete, "Eq. 7 with the matched position in the depth-change terms (exact in translation); false: the literal instantaneous model."));
  t.add(EGOTRACK_KEY(stereo.vo_threshold, "RANSAC inlier threshold on the flow residual, pixels."));
  t.add(EGOTRACK_KEY(stereo.vo_iterations, "RANSAC iterations over 3-point samples."));
  t.add(EGOTRACK_KEY(stereo.vo_refine, "Refine the rigid motion on the inliers with cv::solvePnPRefineLM."));
  t.add(EGOTRACK_KEY(stereo.vo_min_points, "Fewer inlier corners: the motion is not ok."));
  t.add(EGOTRACK_KEY(stereo.vo_min_inlier_share, "A smaller share of the points as inliers: the motion is not ok."));
  t.add(EGOTRACK_KEY(stereo.vo_seed, "RANSAC random seed."));
  t.add(EGOTRACK_KEY(stereo.residual_normalize, "Divide the residual flow by its predicted std (flow and disparity noise); false: pixels."));
  t.add(EGOTRACK_KEY(stereo.flow_sigma, "Assumed std of the mixed flow, pixels (residual_normalize)."));
  t.add(EGOTRACK_KEY(stereo.disparity_sigma, "Assumed std of the disparity, pixels (residual_normalize)."));
  t.add(EGOTRACK_KEY(stereo.residual_floor, "Evidence = clamp((r - residual_floor) / residual_scale, 0, 1)."));
  t.add(EGOTRACK_KEY(stereo.residual_scale, "See residual_floor (sigmas, or pixels without residual_normalize)."));
  t.add(EGOTRACK_KEY(stereo.margin, "Pixels this close to the border are invalid."));
  t.add(EGOTRACK_KEY(stereo.min_texture, "Pixels whose 5x5 mean horizontal gradient (|Sobel x|, grey levels) is below this are invalid (seed 002 computes on edges only); 0 = off."));
  t.add(EGOTRACK_KEY(stereo.seg_min_threshold, "Seed 002 boxes: lower bound of the Otsu threshold on the residual."));
  t.add(EGOTRACK_KEY(stereo.seg_close, "Seed 002 boxes: closing before connected components (0 = off)."));
  t.add(EGOTRACK_KEY(stereo.seg_min_area, "Seed 002 boxes: components with fewer pixels are dropped."));
  t.add(EGOTRACK_KEY(stereo.seg_min_side, "Seed 002 boxes: boxes narrower or lower than this are dropped, pixels."));
  t.add(EGOTRACK_KEY(stereo.seg_max_box_area, "Seed 002 boxes: larger boxes than this share of the frame are dropped."));

  for (std::size_t i = 0; i < t.entries.size(); ++i) {
    if (!t.key_index.emplace(t.entries[i].info.key, i).second) {
      throw std::logic_error("config table: key '" + t.entries[i].info.key + "' listed twice");
    }
    t.keys.push_back(t.entries[i].info);
  }
  for (std::size_t i = 0; i < t.sections.size(); ++i) t.section_index.emplace(t.sections[i].key, i);
  return t;
}

#undef EGOTRACK_KEY
#undef EGOTRACK_SECTION

const Table& table() {
  static const Table t = build_table();
  return t;
}

// ---------------------------------------------------------------------------------------------
// Messages.

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// " (did you mean 'filter.n_max'?)" when a known key or section is close, else "".
std::string suggestion(std::string_view key) {
  std::string best;
  std::size_t best_distance = 3;  // at most two edits away
  auto consider = [&](const std::string& candidate) {
    if (candidate.empty()) return;
    const std::size_t d = edit_distance(key, candidate);
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  };
  for (const auto& e : table().entries) consider(e.info.key);
  for (const auto& s : table().sections) consider(s.key);
  return best.empty() ? std::string{} : fmt::format(" (did you mean '{}'?)", best);
}

std::string describe(const YAML::Node& n) {
  if (n.IsMap()) return "a map";
  if (n.IsSequence()) return "a list";
  if (n.IsNull()) return "no value";
  return fmt::format("'{}'", n.Scalar());
}

// "file:line: " (or "file: " or "") for messages.
std::string where(std::string_view source, int line) {
  if (source.empty()) return {};
  if (line <= 0) return fmt::format("{}: ", source);
  return fmt::format("{}:{}: ", source, line);
}

int line_of(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.is_null() ? 0 : m.line + 1;
}

// ---------------------------------------------------------------------------------------------
// Loading.

struct LoadState {
  std::string_view source;
  std::map<std::string, int, std::less<>> lines;  // key -> line where the file set it
};

void load_value(Root& config, const std::string& key, const YAML::Node& value, int line, LoadState& state);

void load_map(Root& config, const std::string& prefix, const YAML::Node& map, LoadState& state) {
  for (const auto& kv : map) {
    const YAML::Node& name = kv.first;
    const int line = line_of(name);
    if (!name.IsScalar()) {
      throw ConfigError(fmt::format("{}keys must be plain names, got {}", where(state.source, line), describe(name)));
    }
    const std::string key = prefix.empty() ? name.Scalar() : prefix + "." + name.Scalar();
    load_value(config, key, kv.second, line, state);
  }
}

void load_value(Root& config, const std::string& key, const YAML::Node& value, int line, LoadState& state) {
  const Table& t = table();
  if (auto it = state.lines.find(key); it != state.lines.end()) {
    throw ConfigError(fmt::format("{}key '{}' given twice (first on line {})", where(state.source, line), key, it->second));
  }
  if (const Entry* e = t.find_key(key)) {
    if (!e->load(config, value)) {
      throw ConfigError(fmt::format("{}{} must be {}, got {}", where(state.source, line), key, e->expected, describe(value)));
    }
    state.lines.emplace(key, line);
    return;
  }
  if (t.find_section(key) != nullptr) {
    if (value.IsNull()) return;  // an empty section (all its keys commented out)
    if (!value.IsMap()) {
      throw ConfigError(fmt::format("{}{} must be a map of keys, got {}", where(state.source, line), key, describe(value)));
    }
    load_map(config, key, value, state);
    return;
  }
  throw ConfigError(fmt::format("{}unknown key '{}'{}", where(state.source, line), key, suggestion(key)));
}

// validate() names keys relative to their struct ("features.klt_window"); give the full key
// the file uses ("ego.features.klt_window") and its line. The original message stays a
// suffix, so it reads as validate() wrote it.
std::string qualify(std::string_view message, const LoadState& state) {
  const Table& t = table();
  const std::string_view token = message.substr(0, message.find(' '));
  std::string full(token);
  if (t.find_key(token) == nullptr && t.find_section(token) == nullptr) {
    const std::string suffix = "." + std::string(token);
    int matches = 0;
    for (const auto& e : t.entries) {
      const std::string& k = e.info.key;
      if (k.size() > suffix.size() && k.compare(k.size() - suffix.size(), suffix.size(), suffix) == 0) {
        full = k;
        ++matches;
      }
    }
    if (matches != 1) full = token;
  }
  int line = 0;
  if (auto it = state.lines.find(full); it != state.lines.end()) line = it->second;
  const std::string prefix = full.substr(0, full.size() - token.size());
  return where(state.source, line) + prefix + std::string(message);
}

void validate_qualified(const Root& config, const LoadState& state) {
  try {
    cli::validate(config);
  } catch (const ConfigError& e) {
    throw ConfigError(qualify(e.what(), state));
  }
}

std::string full_doc(const ConfigKey& k) {
  std::string doc = k.doc;
  if (!k.choices.empty()) {
    doc += " One of: ";
    for (std::size_t i = 0; i < k.choices.size(); ++i) doc += (i ? ", " : "") + k.choices[i];
    doc += ".";
  }
  return doc;
}

// `tracker` with every other part of AppConfig at its defaults.
AppConfig with_tracker(TrackerConfig tracker) {
  AppConfig out;
  static_cast<TrackerConfig&>(out) = std::move(tracker);
  return out;
}

std::vector<std::string> split_key(std::string_view key) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    parts.emplace_back(key.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
    if (dot == std::string_view::npos) return parts;
    start = dot + 1;
  }
}

std::string join_key(const std::vector<std::string>& parts, std::size_t count) {
  std::string out;
  for (std::size_t i = 0; i < count; ++i) out += (i ? "." : "") + parts[i];
  return out;
}

}  // namespace

void validate(const AppConfig& config) {
  egotrack::validate(static_cast<const TrackerConfig&>(config));
  egotrack::validate(config.detection);
  egotrack::validate(config.render);
  egotrack::validate(config.eval);
  egotrack::validate(config.stereo);
}

const std::vector<ConfigKey>& config_keys() { return table().keys; }
const std::vector<ConfigSection>& config_sections() { return table().sections; }

std::string dump_config_yaml(const TrackerConfig& config) { return dump_config_yaml(with_tracker(config)); }

std::string dump_config_yaml(const AppConfig& config) {
  const Table& t = table();
  std::string out =
      "# egotrack configuration. Every key is optional: a key left out keeps its default.\n"
      "# Use it with 'egotrack track INPUT --config FILE'; check it with 'egotrack config --check FILE'.\n";
  std::vector<std::string> open;  // path of the section being written
  std::set<std::string> closed;
  for (const Entry& e : t.entries) {
    const std::vector<std::string> parts = split_key(e.info.key);
    std::size_t common = 0;
    while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common]) ++common;
    while (open.size() > common) {
      closed.insert(join_key(open, open.size()));
      open.pop_back();
    }
    while (open.size() + 1 < parts.size()) {
      open.push_back(parts[open.size()]);
      const std::string path = join_key(open, open.size());
      // A section split in two would be written as two maps with the same name.
      if (closed.count(path) != 0) throw std::logic_error("config table: the keys of '" + path + "' are not together");
      const ConfigSection* s = t.find_section(path);
      const std::string indent(2 * (open.size() - 1), ' ');
      if (open.size() == 1) out += "\n";
      if (s != nullptr) out += indent + "# " + s->doc + "\n";
      out += indent + open.back() + ":\n";
    }
    const std::string indent(2 * open.size(), ' ');
    if (open.empty()) out += "\n";
    out += indent + "# " + full_doc(e.info) + "\n";
    out += indent + parts.back() + ": " + e.dump(config) + "\n";
  }
  return out;
}

std::string dump_config_markdown(const AppConfig& config) {
  const Table& t = table();
  auto cell = [](std::string s) {
    std::string out;
    for (const char ch : s) {
      if (ch == '|') out += '\\';
      out += ch;
    }
    return out;
  };
  std::string out = "| Key | Default | Meaning |\n|---|---|---|\n";
  std::string section;
  for (const Entry& e : t.entries) {
    const auto dot = e.info.key.rfind('.');
    const std::string parent = dot == std::string::npos ? std::string{} : e.info.key.substr(0, dot);
    if (parent != section) {
      section = parent;
      if (const ConfigSection* s = t.find_section(parent); s != nullptr && !parent.empty()) {
        out += fmt::format("| **`{}`** | | *{}* |\n", parent, cell(s->doc));
      }
    }
    out += fmt::format("| `{}` | `{}` | {} |\n", e.info.key, cell(e.dump(config)), cell(full_doc(e.info)));
  }
  return out;
}

AppConfig parse_config_yaml(std::string_view text, std::string_view source, AppConfig base) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    const int line = e.mark.is_null() ? 0 : e.mark.line + 1;
    throw InputError(fmt::format("{}not valid YAML: {}", where(source.empty() ? "config" : source, line), e.msg));
  }
  LoadState state{source, {}};
  if (root.IsMap()) {
    load_map(base, "", root, state);
  } else if (!root.IsNull()) {
    throw InputError(fmt::format("{}a config file must be a map of keys, got {}",
                                 where(source.empty() ? "config" : source, line_of(root)), describe(root)));
  }
  validate_qualified(base, state);
  return base;
}

AppConfig load_app_config(const std::filesystem::path& file, AppConfig base) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw InputError(fmt::format("{}: cannot read config file: {}", file.string(),
                                 std::filesystem::exists(file, ec) ? "not a regular file" : "no such file"));
  }
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw InputError(fmt::format("{}: cannot read config file", file.string()));
  return parse_config_yaml(text.str(), file.string(), std::move(base));
}

TrackerConfig load_config_yaml(const std::filesystem::path& file, TrackerConfig base) {
  return load_app_config(file, with_tracker(std::move(base)));  // sliced on purpose
}

std::string get_config_value(const AppConfig& config, std::string_view key) {
  const Entry* e = table().find_key(key);
  if (e == nullptr) throw ConfigError(fmt::format("unknown key '{}'{}", key, suggestion(key)));
  return e->dump(config);
}

void set_config_value(AppConfig& config, std::string_view key, std::string_view value) {
  YAML::Node node;
  try {
    node = YAML::Load(std::string(value));
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("{}: value '{}' is not valid YAML: {}", key, value, e.msg));
  }
  LoadState state{};
  load_value(config, std::string(key), node, 0, state);
}

AppConfig load_effective_config(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  AppConfig config = file.empty() ? AppConfig{} : load_app_config(file);
  if (overrides.empty()) return config;
  LoadState state{"--set", {}};
  for (const std::string& item : overrides) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw ConfigError(fmt::format("--set '{}': expected KEY=VALUE, e.g. filter.n_max=8000", item));
    }
    const std::string key = item.substr(0, eq);
    YAML::Node node;
    try {
      node = YAML::Load(item.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      throw ConfigError(fmt::format("--set {}: value '{}' is not valid YAML: {}", key, item.substr(eq + 1), e.msg));
    }
    state.lines.erase(key);  // a later --set may repeat a key on purpose
    load_value(config, key, node, 0, state);
  }
  // The bad value may come from the file or from --set: name only the key.
  validate_qualified(config, LoadState{});
  return config;
}

}  // namespace egotrack::cli
