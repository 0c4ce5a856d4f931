#include "confmap/core/options.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace confmap {
namespace {

enum class Color { kRed, kGreen };

struct Inner {
  int count = 3;
};
struct Outer {
  float size = 0.5f;
  bool enabled = false;
  std::string name = "x";
  Color color = Color::kRed;
  Inner inner;
};

template <class V>
void VisitFields(V& v, Inner& o) {
  v("count", o.count);
}
template <class V>
void VisitFields(V& v, Outer& o) {
  v("size", o.size);
  v("enabled", o.enabled);
  v("name", o.name);
  v("color", o.color);
  v("inner", o.inner);
}

}  // namespace

template <>
struct EnumNames<Color> {
  static const std::vector<std::pair<Color, std::string>>& Get() {
    static const std::vector<std::pair<Color, std::string>> names{{Color::kRed, "red"}, {Color::kGreen, "green"}};
    return names;
  }
};

namespace {

Outer Load(const std::string& text) {
  Outer o;
  OptionsReader reader(YAML::Load(text), "cfg.yaml");
  VisitFields(reader, o);
  reader.Finish();
  return o;
}

std::string ErrorOf(const std::string& text) {
  try {
    Load(text);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Options, ReadsEveryFieldKindAndKeepsDefaults) {
  Outer o = Load("size: 0.25\ncolor: green\ninner: {count: 7}\n");
  EXPECT_FLOAT_EQ(o.size, 0.25f);
  EXPECT_EQ(o.color, Color::kGreen);
  EXPECT_EQ(o.inner.count, 7);
  EXPECT_FALSE(o.enabled);
  EXPECT_EQ(o.name, "x");
}

TEST(Options, UnknownKeyNamesItsPath) {
  EXPECT_EQ(ErrorOf("inner: {cuont: 7}\n"), "cfg.yaml.inner: unknown option 'cuont'");
}

// yaml-cpp keeps the first of two equal keys; the second must not be dropped silently. Control:
// the same keys once each load.
TEST(Options, ARepeatedKeyIsAnErrorWithItsLine) {
  EXPECT_EQ(ErrorOf("size: 0.5\ninner: {count: 2}\nsize: 0.75\n"), "cfg.yaml: line 3: option 'size' is given twice");
  EXPECT_EQ(ErrorOf("inner: {count: 2, count: 3}\n"), "cfg.yaml.inner: line 1: option 'count' is given twice");
  EXPECT_EQ(ErrorOf("size: 0.5\ninner: {count: 2}\n"), "");
}

TEST(Options, WrongTypeNamesKeyAndExpectation) {
  EXPECT_EQ(ErrorOf("size: big\n"), "cfg.yaml.size: expected a number, got 'big'");
  EXPECT_EQ(ErrorOf("inner: {count: 1.5}\n"), "cfg.yaml.inner.count: expected an integer, got '1.5'");
  EXPECT_EQ(ErrorOf("color: blue\n"), "cfg.yaml.color: 'blue' is not one of red|green");
  EXPECT_EQ(ErrorOf("inner: 3\n"), "cfg.yaml.inner: expected a map of options");
}

// A map or a list used as a key (also as fuzzing finds them, `? z: 2.5`) is an error naming the
// file and line, not a yaml-cpp conversion exception; so is a folder given as the file.
TEST(Options, NonScalarKeysAndFoldersAreErrorsNamingTheFile) {
  EXPECT_EQ(ErrorOf("? [a]\n: 1\n"), "cfg.yaml: line 1: an option name must be a plain word, not a list");
  EXPECT_EQ(ErrorOf("{a: 1}: 2\n"), "cfg.yaml: line 1: an option name must be a plain word, not a map");
  EXPECT_EQ(ErrorOf("size: 0.5\n? z: 2.5\n"), "cfg.yaml: line 2: an option name must be a plain word, not a map");
  EXPECT_EQ(ErrorOf("inner:\n  ? [count]\n  : 1\n"),
            "cfg.yaml.inner: line 2: an option name must be a plain word, not a list");
  Outer o;
  const std::string dir = std::filesystem::temp_directory_path().string();
  try {
    LoadOptionsFile(dir, o);
    ADD_FAILURE() << "a folder loaded as options";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), dir + ": cannot open the config file (it is a folder)");
  }
}

TEST(Options, WrittenYamlLoadsBackToTheSameValues) {
  Outer o;
  o.size = 0.125f;
  o.enabled = true;
  o.color = Color::kGreen;
  o.inner.count = 11;
  const Outer back = Load(OptionsToYaml(o));
  EXPECT_FLOAT_EQ(back.size, 0.125f);
  EXPECT_TRUE(back.enabled);
  EXPECT_EQ(back.color, Color::kGreen);
  EXPECT_EQ(back.inner.count, 11);
}

// An unset field (NaN, as fuse-depth's intrinsics before they are given) and infinities are
// written in YAML's spelling, so an echoed config.yaml loads back; "nan" as fmt writes it does not.
TEST(Options, NotANumberAndInfinitiesRoundTrip) {
  for (const float value : {NAN, INFINITY, -INFINITY}) {
    Outer o;
    o.size = value;
    const std::string yaml = OptionsToYaml(o);
    const Outer back = Load(yaml);
    if (std::isnan(value)) EXPECT_TRUE(std::isnan(back.size)) << yaml;
    else EXPECT_EQ(back.size, value) << yaml;
  }
  EXPECT_NE(ErrorOf("size: nan\n").find("cfg.yaml.size: expected a number, got 'nan'"), std::string::npos);
}

TEST(Options, APresetKeyIsHandedOnBeforeTheFileValuesThatOverrideIt) {
  const std::string path = ::testing::TempDir() + "/preset_options.yaml";
  {
    std::ofstream(path) << "size: 0.25\npreset: big\n";
  }
  Outer o;
  std::string seen_name, seen_where;
  LoadOptionsFile(path, o, [&](const std::string& name, const std::string& where) {
    seen_name = name;
    seen_where = where;
    o.size = 4.0f;  // what a preset sets; the file's own size must win
    o.inner.count = 9;
  });
  EXPECT_EQ(seen_name, "big");
  EXPECT_EQ(seen_where, path + ".preset");
  EXPECT_FLOAT_EQ(o.size, 0.25f);
  EXPECT_EQ(o.inner.count, 9);
  // Control: a loader that takes no preset refuses the key by name.
  Outer plain;
  try {
    LoadOptionsFile(path, plain);
    ADD_FAILURE() << "a preset key was accepted without a preset hook";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("preset"), std::string::npos) << e.what();
  }
}

// Control for the preset's own check: a repeated preset is named as repeated, as any other key,
// not as the unknown key the second one would be once the first is taken.
TEST(Options, APresetGivenTwiceIsNamedAsGivenTwice) {
  YAML::Node root = YAML::Load("preset: quality\nsize: 0.25\npreset: paper\n");
  std::string message;
  try {
    TakePreset(root, "cfg.yaml", [](const std::string&, const std::string&) {});
  } catch (const Error& e) {
    message = e.what();
  }
  EXPECT_EQ(message, "cfg.yaml: line 3: option 'preset' is given twice");
  YAML::Node once = YAML::Load("preset: quality\nsize: 0.25\n");
  std::string taken;
  TakePreset(once, "cfg.yaml", [&](const std::string& name, const std::string&) { taken = name; });
  EXPECT_EQ(taken, "quality");
}

TEST(Options, FindsConfigArgumentInBothSpellings) {
  const char* a[] = {"confmap", "run", "--config", "a.yaml"};
  const char* b[] = {"confmap", "run", "--config=b.yaml"};
  const char* c[] = {"confmap", "run"};
  EXPECT_EQ(FindArgument(4, a, "--config"), "a.yaml");
  EXPECT_EQ(FindArgument(3, b, "--config"), "b.yaml");
  EXPECT_EQ(FindArgument(2, c, "--config"), "");
  const char* d[] = {"confmap", "run", "--configs=x", "--preset=paper"};
  EXPECT_EQ(FindArgument(4, d, "--config"), "");
  EXPECT_EQ(FindArgument(4, d, "--preset"), "paper");
}

}  // namespace
}  // namespace confmap
