#include <gtest/gtest.h>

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
  EXPECT_EQ(parse_estimator_kind("three-best"), EstimatorKind::ThreeBest);
  EXPECT_EQ(parse_feature_kind("sift"), FeatureKind::Sift);
  EXPECT_EQ(parse_warp_model("pseudo-perspective"), WarpModelKind::PseudoPerspective);
  EXPECT_THROW((void)parse_warp_model("cubic"), ConfigError);
  EXPECT_THROW((void)parse_estimator_kind(""), ConfigError);
}
