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
