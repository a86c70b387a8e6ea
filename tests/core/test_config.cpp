#include <gtest/gtest.h>

#include <cmath>

#include "egotrack/config.hpp"
#include "egotrack/core/error.hpp"

using namespace egotrack;

TEST(Config, DefaultsAreValid) { EXPECT_NO_THROW(validate(TrackerConfig{})); }

TEST(Config, ErrorNamesTheKey) {
  auto expect_error = [](TrackerConfig c, const std::string& key) {
    try {
      validate(c);
      ADD_FAILURE() << "no error for " << key;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  TrackerConfig c;
  c.filter.n_min = 6000;
  c.filter.n_max = 5000;
  expect_error(c, "filter.n_min");
  c = {};
  c.filter.window = 0;
  expect_error(c, "filter.window");
  c = {};
  c.filter.position_noise = -1;
  expect_error(c, "filter.position_noise");
  c = {};
  c.filter.inject_evidence = 1.5;
  expect_error(c, "filter.inject_evidence");
  c = {};
  c.ego.features.klt_window = 4;
  expect_error(c, "features.klt_window");
}

TEST(Config, ParsesNames) {
  EXPECT_EQ(parse_enum<EstimatorKind>("three-best"), EstimatorKind::ThreeBest);
  EXPECT_EQ(parse_enum<FeatureKind>("sift"), FeatureKind::Sift);
  EXPECT_EQ(parse_enum<WarpModelKind>("pseudo-perspective"), WarpModelKind::PseudoPerspective);
  EXPECT_THROW((void)parse_enum<WarpModelKind>("cubic"), ConfigError);
  EXPECT_THROW((void)parse_enum<EstimatorKind>(""), ConfigError);
}

TEST(Config, BoundsCheckAndSayTheirRange) {
  EXPECT_TRUE(in(0, 1).contains(1.0));
  EXPECT_FALSE(in_open_closed(0, 1).contains(0.0));
  EXPECT_FALSE(non_negative().contains(std::nan("")));
  EXPECT_FALSE(Bounds{}.contains(HUGE_VAL));  // every number must be finite
  EXPECT_TRUE(at_least(3).odd().contains(5));
  EXPECT_FALSE(at_least(3).odd().contains(4));
  EXPECT_TRUE(at_least(3).odd().or_zero().contains(0));
  EXPECT_FALSE(at_least(3).odd().or_zero().contains(1));
  EXPECT_EQ(in_open_closed(0, 1).rule(), "lie in (0, 1]");
  EXPECT_EQ(at_least(8).rule(), "be at least 8");
  EXPECT_EQ(positive().rule(), "be positive");
  EXPECT_EQ(non_negative().rule(), "not be negative");
  EXPECT_EQ(at_least(3).odd().or_zero().rule(), "be 0 or odd and at least 3");
  EXPECT_EQ(in(2, 51).or_zero().rule(), "be 0 or in [2, 51]");
}

TEST(Config, RulesNameBothKeysWithTheirValues) {
  TrackerConfig c;
  c.ego.features.detect_level = 4;
  try {
    validate(c);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "ego.features.detect_level (4) must not exceed ego.features.klt_levels (3)");
    EXPECT_EQ(e.key(), "ego.features.detect_level");
  }
  // A stage validated on its own names the same full key.
  FeatureConfig f;
  f.detect_level = 4;
  EXPECT_THROW(validate(f), ConfigError);
  try {
    validate(f);
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "ego.features.detect_level");
  }
}

// Issue 13, item 5: sizes in the scene's pixels follow the working width.
TEST(Config, SizesInTheScenesPixelsScaleWithTheWidth) {
  TrackerConfig c;
  c.pixel_scale_width = 0;
  EXPECT_EQ(scaled_to_width(c, 1280).filter.bin_size, c.filter.bin_size) << "pixel_scale_width 0 scales nothing";

  c.pixel_scale_width = 320;
  const TrackerConfig same = scaled_to_width(c, 320);
  EXPECT_EQ(same.filter.window, c.filter.window);
  EXPECT_EQ(same.tracks.gate, c.tracks.gate);

  const TrackerConfig twice = scaled_to_width(c, 640);
  EXPECT_DOUBLE_EQ(twice.filter.bin_size, 2 * c.filter.bin_size);
  EXPECT_DOUBLE_EQ(twice.filter.bin_velocity, 2 * c.filter.bin_velocity);
  EXPECT_DOUBLE_EQ(twice.filter.position_noise, 2 * c.filter.position_noise);
  EXPECT_DOUBLE_EQ(twice.filter.velocity_noise, 2 * c.filter.velocity_noise);
  EXPECT_DOUBLE_EQ(twice.cluster.cell, 2 * c.cluster.cell);
  EXPECT_DOUBLE_EQ(twice.tracks.gate, 2 * c.tracks.gate);
  EXPECT_DOUBLE_EQ(twice.tracks.min_own_speed, 2 * c.tracks.min_own_speed);
  EXPECT_EQ(twice.cluster.motion_search, 2 * c.cluster.motion_search);
  // The window is odd (centred on the particle): 9 * 2 = 18 -> 19.
  EXPECT_EQ(twice.filter.window % 2, 1);
  EXPECT_NEAR(twice.filter.window, 2 * c.filter.window, 1);

  // What is not a size in the scene stays: counts, shares, registration noise in pixels.
  EXPECT_EQ(twice.filter.n_max, c.filter.n_max);
  EXPECT_EQ(twice.cluster.min_particles, c.cluster.min_particles);
  EXPECT_EQ(twice.ego.two_pass.epsilon, c.ego.two_pass.epsilon);
  EXPECT_EQ(twice.compensation.margin, c.compensation.margin);
  EXPECT_EQ(twice.pixel_scale_width, c.pixel_scale_width);

  // Far from the reference the results stay inside their bounds, so they validate.
  for (const int width : {16, 17, 100, 427, 854, 1920, 16384}) {
    const TrackerConfig s = scaled_to_width(c, width);
    EXPECT_NO_THROW(validate(s)) << width;
    EXPECT_LE(s.cluster.motion_search, 16) << width;
    EXPECT_GT(s.filter.bin_size, 0.0) << width;
    EXPECT_GE(s.filter.window, 1) << width;
  }
  EXPECT_EQ(scaled_to_width(c, 16384).cluster.motion_search, 16) << "kept inside [0, 16]";
}

TEST(Config, KeysThatScaleSayItInTheirDocs) {
  const std::string dump = dump_config_markdown(Config{});
  for (const char* key : {"`filter.bin_size`", "`filter.window`", "`cluster.cell`", "`tracks.gate`"}) {
    const auto at = dump.find(key);
    ASSERT_NE(at, std::string::npos) << key;
    const std::string row = dump.substr(at, dump.find('\n', at) - at);
    EXPECT_NE(row.find("Scales with the working width"), std::string::npos) << row;
  }
  const auto at = dump.find("`filter.n_max`");
  ASSERT_NE(at, std::string::npos);
  EXPECT_EQ(dump.substr(at, dump.find('\n', at) - at).find("Scales"), std::string::npos);
}
