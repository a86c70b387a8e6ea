// YAML configuration files: dump / load round trip, coverage of every field, error messages,
// the egotrack config command and docs/configuration.md.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/config_codec.hpp"
#include "egotrack/config.hpp"
#include "egotrack/core/error.hpp"
#include "test_support.hpp"

using namespace egotrack;

namespace {

// The test's own member counter (independent of the one in config_file.cpp): the largest N
// with which T{x1..xN} compiles.
struct Anything {
  template <class T>
  operator T() const;
};
template <class T, std::size_t... I>
constexpr bool initializable(std::index_sequence<I...> /*unused*/) {
  return requires { T{(static_cast<void>(I), Anything{})...}; };
}
template <class T, std::size_t N = 0>
constexpr std::size_t members() {
  if constexpr (N < 64 && initializable<T>(std::make_index_sequence<N + 1>{})) {
    return members<T, N + 1>();
  } else {
    return N;
  }
}
// The counter itself, on a struct with every kind of member the configs use (hand-counted;
// not a config struct, so adding config fields never touches this).
struct Probe {
  struct Inner {
    int a = 0;
    double b = 0;
  };
  int i = 1;
  unsigned u = 2;
  double d = 0.5;
  bool b = true;
  FeatureKind kind = FeatureKind::Orb;
  std::vector<int> list{1};
  std::string text;
  Inner inner;
};
static_assert(members<Probe>() == 8);
static_assert(members<Probe::Inner>() == 2);
struct DerivedProbe : Probe {
  int extra = 0;
};
static_assert(members<DerivedProbe>() == 2);  // the base counts as one

// Every config struct and where it sits in the file. A struct added to TrackerConfig or
// Config changes its member count and fails EveryFieldIsInTheTable until it is listed
// here and in the table.
std::map<std::string, std::size_t> struct_members() {
  return {
      // The root holds TrackerConfig's members and Config's own (the base is one of them).
      {"", members<TrackerConfig>() + members<Config>() - 1},
      {"ego", members<EstimatorConfig>()},
      {"ego.features", members<FeatureConfig>()},
      {"ego.two_pass", members<TwoPassConfig>()},
      {"ego.three_best", members<ThreeBestConfig>()},
      {"ego.ransac", members<RansacConfig>()},
      {"ego.fourier_mellin", members<FourierMellinConfig>()},
      {"ego.epipolar", members<EpipolarConfig>()},
      {"ego.hybrid", members<HybridConfig>()},
      {"ego.verify", members<VerifyConfig>()},
      {"evidence", members<EvidenceConfig>()},
      {"evidence.flow", members<FlowEvidenceConfig>()},
      {"evidence.background", members<BackgroundEvidenceConfig>()},
      {"evidence.epipolar", members<EpipolarEvidenceConfig>()},
      {"compensation", members<CompensationConfig>()},
      {"filter", members<ParticleFilterConfig>()},
      {"cluster", members<ClusterConfig>()},
      {"tracks", members<TrackManagerConfig>()},
      {"detection", members<DetectionConfig>()},
      {"render", members<RenderConfig>()},
      {"eval", members<EvaluationConfig>()},
      {"stereo", members<StereoConfig>()},
  };
}

std::string parent_of(const std::string& key) {
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? std::string{} : key.substr(0, dot);
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// A valid value different from the current one, as YAML text. Choices take the last name
// that differs, so that all keys changed together still validate (three-best needs affine).
std::string other_value(const ConfigKey& k, const std::string& current) {
  switch (k.kind) {
    case ValueKind::Integer:
    case ValueKind::Unsigned: {
      // "0 = off" keys whose range starts higher (working_width: 0 or [16, ...]) go to that start.
      const auto range = k.bounds.find("0 or in [");
      if (current == "0" && range != std::string::npos) return k.bounds.substr(range + 9, k.bounds.find(',', range) - range - 9);
      return std::to_string(std::stoll(current) + 2);  // +2 keeps odd sizes odd
    }
    case ValueKind::Number: {
      const double v = std::stod(current);
      if (v != 0.0) return fmt::format("{}", v * 0.5);  // halving keeps shares and bounds valid
      // 0 is often "off" beside a range that starts higher (descriptor_size: 0 or [1, 128]).
      for (const char* candidate : {"0.25", "1"}) {
        Config probe;
        try {
          set_config_value(probe, k.key, candidate);
          validate(probe);
          return candidate;
        } catch (const ConfigError&) {
        }
      }
      return "0.25";
    }
    case ValueKind::Boolean: return current == "true" ? "false" : "true";
    case ValueKind::Choice:
      for (auto it = k.choices.rbegin(); it != k.choices.rend(); ++it) {
        if (*it != current) return *it;
      }
      return current;
    case ValueKind::IntegerList: return current == "[]" ? "[7]" : current.substr(0, current.size() - 1) + ", 7]";
    case ValueKind::Text: return "\"" + current.substr(1, current.size() - 2) + "x\"";
  }
  return current;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }

}  // namespace

// A stage that exists only in this test: its keys are described beside its struct, as a
// real stage's are, and nothing else knows them.
namespace probe_stage {
struct ProbeConfig {
  static constexpr std::string_view key_path = "probe";
  int answer = 42;
  egotrack::FeatureKind kind = egotrack::FeatureKind::Orb;
};
template <class Keys>
void describe(Keys& k, ProbeConfig& c) {
  k(c.answer, "answer", "A key that exists only in its stage's description.", egotrack::in(1, 100));
  k(c.kind, "kind", "An enum key of that stage.");
}
// The program's configuration with the probe stage added, as a new stage would be.
struct ProbeRoot : egotrack::Config {
  ProbeConfig probe;
};
template <class Keys>
void describe(Keys& k, ProbeRoot& c) {
  describe(k, static_cast<egotrack::Config&>(c));
  k.section(c.probe, "probe", "A stage of the test.");
}
// A section whose struct says it lives elsewhere.
struct MisplacedRoot {
  ProbeConfig other;
};
template <class Keys>
void describe(Keys& k, MisplacedRoot& c) {
  k.section(c.other, "other", "key_path says probe");
}
}  // namespace probe_stage

TEST(ConfigFile, AKeyOfAStageReachesEveryCodec) {
  // The codec behind config.hpp (and so behind --config, --set, config --dump and the docs
  // table), instantiated on a root with one more stage: the new key appears everywhere
  // without a line of code outside its stage's describe().
  using Codec = config_codec::Codec<probe_stage::ProbeRoot>;
  const Codec& codec = Codec::instance();
  const auto& keys = codec.keys();
  const auto it = std::find_if(keys.begin(), keys.end(), [](const ConfigKey& k) { return k.key == "probe.answer"; });
  ASSERT_NE(it, keys.end());
  EXPECT_EQ(it->doc, "A key that exists only in its stage's description.");
  EXPECT_EQ(it->kind, ValueKind::Integer);
  EXPECT_EQ(keys.size(), config_keys().size() + 2);

  // The docs table.
  const std::string table = codec.dump_markdown({});
  EXPECT_NE(table.find("| `probe.answer` | `42` | A key that exists only in its stage's description. Must lie in [1, 100]. |"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("| `probe.kind` | `orb` | An enum key of that stage. One of: klt, orb, sift. |"), std::string::npos);

  // The YAML round trip.
  probe_stage::ProbeRoot changed;
  changed.probe.answer = 7;
  changed.probe.kind = FeatureKind::Sift;
  const std::string yaml = codec.dump_yaml(changed);
  EXPECT_NE(yaml.find("\nprobe:\n  # A key that exists only"), std::string::npos) << yaml;
  const auto back = codec.parse_yaml(yaml, "probe.yaml", {});
  EXPECT_EQ(back.probe.answer, 7);
  EXPECT_EQ(back.probe.kind, FeatureKind::Sift);
  EXPECT_EQ(codec.dump_yaml(back), yaml);
  EXPECT_EQ(codec.parse_yaml("probe: {answer: 9}\n", "probe.yaml", {}).probe.answer, 9);

  // --set, as the program applies it, and the key's bounds in validate()'s message.
  EXPECT_EQ(codec.effective({}, {"probe.answer=11", "probe.kind=klt"}).probe.answer, 11);
  EXPECT_EQ(codec.get(codec.effective({}, {"probe.kind=klt"}), "probe.kind"), "klt");
  const std::string e = error_of([&] { (void)codec.effective({}, {"probe.answer=500"}); });
  EXPECT_NE(e.find("probe.answer (500) must lie in [1, 100]"), std::string::npos) << e;
  const std::string line = error_of([&] { (void)codec.parse_yaml("probe:\n  answer: 0\n", "p.yaml", {}); });
  EXPECT_NE(line.find("p.yaml:2: probe.answer (0) must lie in [1, 100]"), std::string::npos) << line;
  EXPECT_NE(error_of([&] { (void)codec.effective({}, {"probe.kind=surf"}); }).find("probe.kind must be one of klt, orb, sift"),
            std::string::npos);

  // A struct validated alone names its keys by key_path, so it must sit there.
  EXPECT_THROW((void)config_codec::Codec<probe_stage::MisplacedRoot>::instance(), std::logic_error);
}

TEST(ConfigFile, DefaultsDumpAndReadBackToTheSameConfig) {
  const std::string dumped = dump_config_yaml(Config{});
  const Config loaded = parse_config_yaml(dumped, "defaults.yaml");
  EXPECT_EQ(dump_config_yaml(loaded), dumped);
  // Read over a base that differs everywhere: the dump must set every key, not rely on
  // the defaults of the base.
  Config base;
  for (const ConfigKey& k : config_keys()) set_config_value(base, k.key, other_value(k, get_config_value(base, k.key)));
  ASSERT_NE(dump_config_yaml(base), dumped);
  EXPECT_EQ(dump_config_yaml(parse_config_yaml(dumped, "defaults.yaml", base)), dumped);
}

TEST(ConfigFile, ChangedFieldsSurviveTheRoundTrip) {
  const std::string text =
      "ego:\n"
      "  kind: ransac\n"
      "  model: homography\n"
      "  features: {kind: orb, max_features: 750, quality_level: 0.0123456789012345}\n"
      "  ransac:\n"
      "    confidence: 0.9999\n"
      "compensation:\n"
      "  keep_raw_diff: false\n"
      "filter:\n"
      "  n_max: 8000\n"
      "  seed: 4000000000\n"
      "  kld_delta: 1e-7\n"
      "threads: 2\n"
      "render:\n"
      "  panels: true\n"
      "  diff_colormap: bone\n"
      "eval:\n"
      "  classes: [1, 2, 7]\n";
  const Config c = parse_config_yaml(text, "changed.yaml");
  EXPECT_EQ(c.ego.kind, EstimatorKind::Ransac);
  EXPECT_EQ(c.ego.model, WarpModelKind::Homography);
  EXPECT_EQ(c.ego.features.kind, FeatureKind::Orb);
  EXPECT_EQ(c.ego.features.max_features, 750);
  EXPECT_EQ(c.ego.features.quality_level, 0.0123456789012345);
  EXPECT_EQ(c.ego.ransac.confidence, 0.9999);
  EXPECT_FALSE(c.compensation.keep_raw_diff);
  EXPECT_EQ(c.filter.n_max, 8000);
  EXPECT_EQ(c.filter.seed, 4000000000u);
  EXPECT_EQ(c.filter.kld_delta, 1e-7);
  EXPECT_EQ(c.threads, 2);
  EXPECT_TRUE(c.render.panels);
  EXPECT_EQ(c.render.diff_colormap, ColorMapKind::Bone);
  EXPECT_EQ(c.eval.classes, (std::vector<int>{1, 2, 7}));
  // Keys left out keep their defaults.
  const Config d;
  EXPECT_EQ(c.filter.n_min, d.filter.n_min);
  EXPECT_EQ(c.ego.features.klt_window, d.ego.features.klt_window);
  EXPECT_EQ(c.tracks.gate, d.tracks.gate);

  const Config again = parse_config_yaml(dump_config_yaml(c), "again.yaml");
  EXPECT_EQ(dump_config_yaml(again), dump_config_yaml(c));
  EXPECT_EQ(again.ego.features.quality_level, 0.0123456789012345);
  EXPECT_EQ(again.filter.seed, 4000000000u);
  EXPECT_EQ(again.filter.kld_delta, 1e-7);
  EXPECT_EQ(again.ego.kind, EstimatorKind::Ransac);
  EXPECT_EQ(again.eval.classes, (std::vector<int>{1, 2, 7}));
  EXPECT_EQ(again.render.diff_colormap, ColorMapKind::Bone);
}

TEST(ConfigFile, AbsentKeysKeepTheBase) {
  Config base;
  base.filter.n_max = 9000;
  base.tracks.gate = 12.5;
  const Config c = parse_config_yaml("filter: {n_min: 600}\n", "part.yaml", base);
  EXPECT_EQ(c.filter.n_min, 600);
  EXPECT_EQ(c.filter.n_max, 9000);
  EXPECT_EQ(c.tracks.gate, 12.5);
  // Dotted keys may be written flat, and count as the same key as the nested form.
  const Config flat = parse_config_yaml("filter.n_max: 7000\nego: {features.kind: sift}\n", "flat.yaml");
  EXPECT_EQ(flat.filter.n_max, 7000);
  EXPECT_EQ(flat.ego.features.kind, FeatureKind::Sift);
  EXPECT_THROW((void)parse_config_yaml("filter.n_max: 7000\nfilter: {n_max: 6000}\n", "twice.yaml"), ConfigError);
  // An empty file and an empty section change nothing.
  EXPECT_EQ(dump_config_yaml(parse_config_yaml("", "empty.yaml", base)), dump_config_yaml(base));
  EXPECT_EQ(dump_config_yaml(parse_config_yaml("filter:\n# n_min: 3\n", "empty.yaml", base)), dump_config_yaml(base));
}

TEST(ConfigFile, DoublesRoundTripExactly) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> mantissa(0.0, 10.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  std::vector<double> values{0.0, 1.0, 0.1, 1.0 / 3.0, 5e-324, 1e300, 123456789.0, 1e16, 2.5e-5};
  for (int i = 0; i < 200; ++i) values.push_back(mantissa(rng) * std::pow(10.0, exponent(rng)));
  for (const double v : values) {
    Config c;
    c.compensation.gradient_suppression = v;  // any non-negative double is valid here
    const Config back = parse_config_yaml(dump_config_yaml(c), "doubles.yaml");
    ASSERT_EQ(back.compensation.gradient_suppression, v) << get_config_value(c, "compensation.gradient_suppression");
  }
}

TEST(ConfigFile, EveryFieldIsInTheTable) {
  // Each section lists as many direct children (keys and subsections) as its struct has
  // members, and every key is distinct.
  const auto expected = struct_members();
  std::map<std::string, std::size_t> children;
  std::set<std::string> keys;
  for (const ConfigKey& k : config_keys()) {
    ++children[parent_of(k.key)];
    EXPECT_TRUE(keys.insert(k.key).second) << k.key;
  }
  std::set<std::string> sections;
  for (const ConfigSection& s : config_sections()) {
    sections.insert(s.key);
    if (!s.key.empty()) ++children[parent_of(s.key)];
  }
  for (const auto& [section, count] : expected) {
    EXPECT_TRUE(sections.count(section)) << "section '" << section << "' missing from the table";
    EXPECT_EQ(children[section], count) << "section '" << section << "': table entries vs struct members";
  }
  for (const ConfigSection& s : config_sections()) {
    EXPECT_TRUE(expected.count(s.key)) << "test does not know section '" << s.key << "'";
    EXPECT_EQ(s.fields, expected.count(s.key) ? expected.at(s.key) : 0) << s.key;
  }
}

TEST(ConfigFile, EveryKeyChangesOnlyItsOwnLineOfTheDump) {
  // Each key, changed alone, changes exactly one line of the dump, the one with its name, and
  // reads back: so no two keys share a field and dump and load agree on every field.
  const Config defaults;
  const std::vector<std::string> base_lines = lines_of(dump_config_yaml(defaults));
  for (const ConfigKey& k : config_keys()) {
    SCOPED_TRACE(k.key);
    if (k.kind == ValueKind::Choice && k.choices.size() < 2) continue;  // no other value to set
    Config c;
    const std::string value = other_value(k, get_config_value(c, k.key));
    set_config_value(c, k.key, value);
    const std::string dumped = dump_config_yaml(c);
    const std::vector<std::string> lines = lines_of(dumped);
    ASSERT_EQ(lines.size(), base_lines.size());
    int changed = 0;
    const std::string leaf = k.key.substr(k.key.rfind('.') + 1);
    for (std::size_t i = 0; i < lines.size(); ++i) {
      if (lines[i] == base_lines[i]) continue;
      ++changed;
      EXPECT_NE(lines[i].find(leaf + ": "), std::string::npos) << lines[i];
    }
    EXPECT_EQ(changed, 1);
    EXPECT_EQ(dump_config_yaml(parse_config_yaml(dumped, "one.yaml")), dumped);
  }
  // All changed together (validates: the choices were picked to be compatible).
  Config all;
  for (const ConfigKey& k : config_keys()) set_config_value(all, k.key, other_value(k, get_config_value(all, k.key)));
  const std::string dumped = dump_config_yaml(all);
  EXPECT_EQ(dump_config_yaml(parse_config_yaml(dumped, "all.yaml")), dumped);
}

TEST(ConfigFile, DumpHasACommentLinePerKeyAndNestedMaps) {
  // Rebuild each key's dotted path from the indentation of the dump.
  const std::vector<std::string> lines = lines_of(dump_config_yaml(Config{}));
  std::map<std::string, std::size_t> key_line;
  std::vector<std::string> path;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    const std::size_t indent = line.find_first_not_of(' ');
    if (indent == std::string::npos || line[indent] == '#') continue;
    ASSERT_EQ(indent % 2, 0u) << line;
    path.resize(std::min(path.size(), indent / 2));
    const std::size_t colon = line.find(':');
    ASSERT_NE(colon, std::string::npos) << line;
    const std::string name = line.substr(indent, colon - indent);
    if (colon + 1 == line.size()) {
      path.push_back(name);  // a section
      continue;
    }
    std::string key;
    for (const auto& p : path) key += p + ".";
    EXPECT_TRUE(key_line.emplace(key + name, i).second) << key + name << " written twice";
  }
  EXPECT_EQ(key_line.size(), config_keys().size());
  for (const ConfigKey& k : config_keys()) {
    ASSERT_TRUE(key_line.count(k.key)) << k.key << " missing from the dump";
    const std::size_t i = key_line[k.key];
    ASSERT_GT(i, 0u);
    EXPECT_NE(lines[i - 1].find("# " + k.doc), std::string::npos) << k.key << ": " << lines[i - 1];
  }
  EXPECT_NE(std::find(lines.begin(), lines.end(), "ego:"), lines.end());
  EXPECT_NE(std::find(lines.begin(), lines.end(), "  features:"), lines.end());
  EXPECT_NE(std::find(lines.begin(), lines.end(), "    kind: klt"), lines.end());
  EXPECT_NE(std::find(lines.begin(), lines.end(), "  kind: two-pass"), lines.end());
  EXPECT_NE(std::find(lines.begin(), lines.end(), "threads: 0"), lines.end());
  EXPECT_NE(std::find(lines.begin(), lines.end(), "  classes: [1]"), lines.end());
}

TEST(ConfigFile, UnknownKeyNamesTheKeyAndTheFile) {
  std::string e = error_of([] { (void)parse_config_yaml("filter:\n  n_maxx: 3\n", "cfg.yaml"); });
  EXPECT_NE(e.find("cfg.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key 'filter.n_maxx'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'filter.n_max'"), std::string::npos) << e;
  e = error_of([] { (void)parse_config_yaml("ego:\n  features:\n    colour: red\n", "cfg.yaml"); });
  EXPECT_NE(e.find("cfg.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key 'ego.features.colour'"), std::string::npos) << e;
  EXPECT_THROW((void)parse_config_yaml("filters: {}\n", "cfg.yaml"), ConfigError);
  EXPECT_THROW((void)parse_config_yaml("filter: {n_min: 5, n_min: 6}\n", "cfg.yaml"), ConfigError);

  // From a real file: the message names the file as given.
  const auto dir = test::scratch("config_file_unknown");
  const auto file = dir / "bad key.yaml";
  write_text(file, "tracks:\n  gate: 30\n  max_mises: 2\n");
  e = error_of([&] { (void)load_config(file); });
  EXPECT_NE(e.find(file.string() + ":3: unknown key 'tracks.max_mises'"), std::string::npos) << e;
}

TEST(ConfigFile, WrongTypeNamesTheKey) {
  auto expect = [](const std::string& text, const std::string& key) {
    try {
      (void)parse_config_yaml(text, "cfg.yaml");
      ADD_FAILURE() << "no error for " << text;
    } catch (const ConfigError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("cfg.yaml"), std::string::npos) << m;
      EXPECT_NE(m.find(key + " must be"), std::string::npos) << m;
    }
  };
  expect("filter:\n  n_min: many\n", "filter.n_min");
  expect("filter:\n  n_min: 2.5\n", "filter.n_min");
  expect("filter:\n  seed: -1\n", "filter.seed");
  expect("filter:\n  kld_delta: small\n", "filter.kld_delta");
  expect("cluster:\n  grow_box: maybe\n", "cluster.grow_box");
  expect("ego:\n  kind: fastest\n", "ego.kind");
  expect("ego:\n  features: {kind: [klt]}\n", "ego.features.kind");
  expect("ego: 3\n", "ego");
  expect("threads:\n", "threads");
  expect("eval: {classes: 1}\n", "eval.classes");
  expect("eval: {classes: [1, x]}\n", "eval.classes");
  expect("render: {particle_colormap: rainbow}\n", "render.particle_colormap");
}

TEST(ConfigFile, OutOfRangeFailsWithValidatesMessage) {
  // The message is validate()'s own (so it names the key), with the file and full key.
  auto validate_message = [](TrackerConfig c) { return error_of([&] { validate(c); }); };
  TrackerConfig c;
  c.ego.features.klt_window = 4;
  std::string expected = validate_message(c);
  std::string e = error_of([] { (void)parse_config_yaml("ego:\n  features:\n    klt_window: 4\n", "cfg.yaml"); });
  EXPECT_NE(e.find(expected), std::string::npos) << e << " / " << expected;
  EXPECT_NE(e.find("cfg.yaml:3: ego.features.klt_window"), std::string::npos) << e;

  c = {};
  c.filter.n_min = 6000;
  expected = validate_message(c);
  e = error_of([] { (void)parse_config_yaml("filter:\n  n_min: 6000\n", "cfg.yaml"); });
  EXPECT_NE(e.find(expected), std::string::npos) << e;
  EXPECT_NE(e.find("filter.n_min"), std::string::npos) << e;

  c = {};
  c.filter.inject_evidence = 1.5;
  expected = validate_message(c);
  e = error_of([] { (void)parse_config_yaml("filter: {inject_evidence: 1.5}\n", "cfg.yaml"); });
  EXPECT_NE(e.find(expected), std::string::npos) << e;

  EXPECT_THROW((void)parse_config_yaml("threads: -1\n", "cfg.yaml"), ConfigError);

  // The program's own sections are validated too.
  RenderConfig r;
  r.font_scale = 9.0;
  expected = error_of([&] { validate(r); });
  e = error_of([] { (void)parse_config_yaml("render:\n  font_scale: 9\n", "cfg.yaml"); });
  EXPECT_NE(e.find("cfg.yaml:2: " + expected), std::string::npos) << e << " / " << expected;
  EvaluationConfig ev;
  ev.classes.clear();
  expected = error_of([&] { validate(ev); });
  e = error_of([] { (void)parse_config_yaml("eval: {classes: []}\n", "cfg.yaml"); });
  EXPECT_NE(e.find(expected), std::string::npos) << e << " / " << expected;
}

TEST(ConfigFile, BadFilesAreInputErrors) {
  EXPECT_THROW((void)load_config("/nonexistent/egotrack.yaml"), InputError);
  const std::string e = error_of([] { (void)load_config("/nonexistent/egotrack.yaml"); });
  EXPECT_NE(e.find("/nonexistent/egotrack.yaml"), std::string::npos) << e;
  EXPECT_THROW((void)parse_config_yaml("filter: [\n", "cfg.yaml"), InputError);
  EXPECT_THROW((void)parse_config_yaml("- 1\n- 2\n", "cfg.yaml"), InputError);
}

TEST(ConfigFile, OverridesApplyAfterTheFile) {
  const auto dir = test::scratch("config_file_overrides");
  write_text(dir / "cfg.yaml", "filter: {n_min: 600, n_max: 7000}\nego: {kind: ransac}\n");
  const Config c = load_effective_config(dir / "cfg.yaml", {"filter.n_max=8000", "ego.features.kind=sift"});
  EXPECT_EQ(c.filter.n_min, 600);
  EXPECT_EQ(c.filter.n_max, 8000);
  EXPECT_EQ(c.ego.kind, EstimatorKind::Ransac);
  EXPECT_EQ(c.ego.features.kind, FeatureKind::Sift);
  EXPECT_EQ(load_effective_config({}, {}).filter.n_max, Config{}.filter.n_max);
  EXPECT_THROW((void)load_effective_config({}, {"filter.n_maxx=3"}), ConfigError);
  EXPECT_THROW((void)load_effective_config({}, {"filter.n_max"}), ConfigError);
  const std::string e = error_of([] { (void)load_effective_config({}, {"filter.n_max=100"}); });
  EXPECT_NE(e.find("filter.n_min"), std::string::npos) << e;  // n_min 500 > n_max 100
  EXPECT_THROW(get_config_value({}, "filter.nope"), ConfigError);
}

TEST(ConfigFile, DocsTableIsGeneratedFromTheTable) {
  const std::string doc = read_text(test::source_dir() / "docs" / "configuration.md");
  ASSERT_FALSE(doc.empty()) << "docs/configuration.md missing";
  const std::string table = dump_config_markdown(Config{});
  EXPECT_NE(doc.find(table), std::string::npos)
      << "docs/configuration.md is out of date: replace its key table with the output of\n"
         "  build/bin/egotrack config --dump --format markdown\n";
}

TEST(ConfigCommand, DumpCheckAndErrors) {
  if (test::cli().empty()) GTEST_SKIP() << "egotrack program not built";
  const auto dir = test::scratch("config_command");
  const std::string cli = test::cli().string();
  ASSERT_EQ(test::run(cli + " config --dump > " + (dir / "dump.yaml").string()), 0);
  EXPECT_EQ(read_text(dir / "dump.yaml"), dump_config_yaml(Config{}));

  write_text(dir / "mine.yaml", "filter:\n  n_max: 8000\n");
  ASSERT_EQ(test::run(cli + " config --dump --config " + (dir / "mine.yaml").string() + " > " +
                      (dir / "mine-dump.yaml").string()),
            0);
  EXPECT_EQ(load_config(dir / "mine-dump.yaml").filter.n_max, 8000);
  EXPECT_EQ(load_config(dir / "mine-dump.yaml").render.panels, Config{}.render.panels);
  EXPECT_EQ(test::run(cli + " config --check " + (dir / "mine-dump.yaml").string() + " > /dev/null"), 0);

  write_text(dir / "bad.yaml", "filter:\n  n_maxx: 8000\n");
  EXPECT_NE(test::run(cli + " config --check " + (dir / "bad.yaml").string() + " 2> " + (dir / "err.txt").string()), 0);
  const std::string err = read_text(dir / "err.txt");
  EXPECT_NE(err.find("bad.yaml:2: unknown key 'filter.n_maxx'"), std::string::npos) << err;
  EXPECT_NE(test::run(cli + " config --dump --config " + (dir / "bad.yaml").string() + " > /dev/null 2>&1"), 0);
  EXPECT_NE(test::run(cli + " config > /dev/null 2>&1"), 0);
}

