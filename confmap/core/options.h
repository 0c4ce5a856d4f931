// Reading and writing options structs as YAML. Each options struct lists its fields once, in a
// `template <class V> void VisitFields(V& v, Options& o)` function next to it; the same list drives
// the loader (which rejects unknown keys and wrong types, naming the key's path) and the writer
// that echoes the effective options into every output folder.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include "confmap/core/error.h"

namespace confmap {

// Specialise for an enum used in options:
//   template <> struct EnumNames<Weighting> { static const std::vector<std::pair<Weighting, std::string>>& Get(); };
template <typename E>
struct EnumNames;

template <typename E>
const std::string& EnumToString(E value) {
  for (const auto& [e, name] : EnumNames<E>::Get())
    if (e == value) return name;
  throw Error("internal: enum value without a name");
}

template <typename E>
std::string EnumChoices() {
  std::string out;
  for (const auto& [e, name] : EnumNames<E>::Get()) out += (out.empty() ? "" : "|") + name;
  return out;
}

// Throws naming `context` and the valid names if `text` is not one of them.
template <typename E>
E EnumFromString(std::string_view text, std::string_view context) {
  for (const auto& [e, name] : EnumNames<E>::Get())
    if (name == text) return e;
  Fail("{}: '{}' is not one of {}", context, text, EnumChoices<E>());
}

// Fills fields from one YAML map. `path` prefixes error messages ("cfg.yaml: tsdf").
class OptionsReader {
 public:
  OptionsReader(YAML::Node node, std::string path);

  template <typename T>
  void operator()(const char* key, T& value) {
    YAML::Node child = Take(key);
    if (!child) return;
    const std::string where = path_ + "." + key;
    if constexpr (std::is_enum_v<T>) {
      value = EnumFromString<T>(Scalar(child, where, "a name"), where);
    } else if constexpr (std::is_same_v<T, bool>) {
      value = Convert<bool>(child, where, "true or false");
    } else if constexpr (std::is_arithmetic_v<T>) {
      value = Convert<T>(child, where, std::is_integral_v<T> ? "an integer" : "a number");
    } else if constexpr (std::is_same_v<T, std::string>) {
      value = Scalar(child, where, "a string");
    } else {
      // A nested options struct.
      if (!child.IsMap()) Fail("{}: expected a map of options", where);
      OptionsReader nested(child, where);
      VisitFields(nested, value);
      nested.Finish();
    }
  }

  // Throws if the map holds a key no field claimed.
  void Finish() const;

 private:
  YAML::Node Take(const char* key);
  static std::string Scalar(const YAML::Node& node, const std::string& where, const char* expected);
  template <typename T>
  static T Convert(const YAML::Node& node, const std::string& where, const char* expected) {
    const std::string text = Scalar(node, where, expected);
    T out{};
    if (!YAML::convert<T>::decode(node, out)) Fail("{}: expected {}, got '{}'", where, expected, text);
    return out;
  }

  YAML::Node node_;
  std::string path_;
  std::vector<std::string> taken_;
};

// Writes fields as a YAML map into an emitter.
class OptionsWriter {
 public:
  explicit OptionsWriter(YAML::Emitter& out) : out_(out) {}

  template <typename T>
  void operator()(const char* key, T& value) {
    out_ << YAML::Key << key << YAML::Value;
    if constexpr (std::is_enum_v<T>) {
      out_ << EnumToString(value);
    } else if constexpr (std::is_floating_point_v<T>) {
      // The shortest text that reads back to the same value; NaN (an unset field) and infinities in
      // YAML's spelling, which the reader takes back.
      if (std::isnan(value)) out_ << ".nan";
      else if (std::isinf(value)) out_ << (value > 0 ? ".inf" : "-.inf");
      else out_ << fmt::format("{}", value);
    } else if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::string>) {
      out_ << value;
    } else {
      out_ << YAML::BeginMap;
      VisitFields(*this, value);
      out_ << YAML::EndMap;
    }
  }

 private:
  YAML::Emitter& out_;
};

// Called with a config file's top-level `preset: NAME` (and where it was read, for messages)
// before any other key is read, so that the file's own values override the preset's
// (pipeline/presets.h). Loaders without one refuse the key as unknown.
using PresetHook = std::function<void(const std::string& name, const std::string& where)>;

// Takes a top-level `preset` key out of `root` and hands it to `on_preset`, if both are there.
void TakePreset(YAML::Node& root, const std::string& path, const PresetHook& on_preset);

// A config is a few KiB: a file over kMaxConfigBytes is refused before it is parsed (a 50 MB list
// would take seconds and gigabytes to be found wrong).
inline constexpr std::uintmax_t kMaxConfigBytes = 1 << 20;
void CheckConfigFileSize(const std::string& path);

// The YAML of a config file, checked: a folder, a missing file, one over kMaxConfigBytes, a syntax
// error or nesting too deep are refused naming the file; an empty file is a null node, and a top
// level other than a map is refused.
YAML::Node LoadConfigYaml(const std::string& path);

// Fills `options` from a YAML map (`where` names it in messages), after handing its top-level
// `preset` to `on_preset`; a null node leaves them as they are.
template <typename Options>
void ReadOptionsYaml(YAML::Node root, const std::string& where, Options& options, const PresetHook& on_preset = {}) {
  if (root.IsNull()) return;
  if (!root.IsMap()) Fail("{}: expected a map of options at the top level", where);
  TakePreset(root, where, on_preset);
  OptionsReader reader(root, where);
  VisitFields(reader, options);
  reader.Finish();
}

// Loads `options` from the YAML file at `path` (a map whose keys are the struct's fields).
template <typename Options>
void LoadOptionsFile(const std::string& path, Options& options, const PresetHook& on_preset = {}) {
  ReadOptionsYaml(LoadConfigYaml(path), path, options, on_preset);
}

template <typename Options>
std::string OptionsToYaml(Options& options) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  OptionsWriter writer(out);
  VisitFields(writer, options);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

// Scans argv for `FLAG VALUE` / `FLAG=VALUE` (`--config`, `--preset`) so that the file or preset
// can be applied before the command line is parsed on top of it (command-line values win). Empty
// if absent.
std::string FindArgument(int argc, const char* const* argv, std::string_view flag);

}  // namespace confmap
