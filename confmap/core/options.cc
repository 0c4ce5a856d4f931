#include "confmap/core/options.h"

#include <algorithm>
#include <cstring>

namespace confmap {

void CheckConfigFileSize(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (!ec && bytes > kMaxConfigBytes)
    Fail("{}: the config file holds {:.1f} MiB; a confmap config is at most {} MiB (a few KiB of options)", path,
         bytes / 1048576.0, kMaxConfigBytes >> 20);
}

OptionsReader::OptionsReader(YAML::Node node, std::string path) : node_(std::move(node)), path_(std::move(path)) {}

YAML::Node OptionsReader::Take(const char* key) {
  taken_.emplace_back(key);
  return node_[key];
}

std::string OptionsReader::Scalar(const YAML::Node& node, const std::string& where, const char* expected) {
  if (!node.IsScalar()) Fail("{}: expected {}", where, expected);
  return node.Scalar();
}

void OptionsReader::Finish() const {
  for (const auto& entry : node_) {
    if (!entry.first.IsScalar())
      Fail("{}: line {}: an option name must be a plain word, not a {}", path_, entry.first.Mark().line + 1,
           entry.first.IsMap() ? "map" : entry.first.IsSequence() ? "list" : "null");
    const std::string key = entry.first.Scalar();
    if (std::find(taken_.begin(), taken_.end(), key) == taken_.end())
      Fail("{}: unknown option '{}'", path_, key);
  }
  // YAML leaves a repeated key to the reader, and yaml-cpp keeps the first: say so instead.
  std::vector<std::string> keys;
  for (const auto& entry : node_) {
    const std::string key = entry.first.Scalar();
    if (std::find(keys.begin(), keys.end(), key) != keys.end())
      Fail("{}: line {}: option '{}' is given twice", path_, entry.first.Mark().line + 1, key);
    keys.push_back(key);
  }
}

std::string FindArgument(int argc, const char* const* argv, std::string_view flag) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == flag && i + 1 < argc) return argv[i + 1];
    if (arg.size() > flag.size() && arg.substr(0, flag.size()) == flag && arg[flag.size()] == '=')
      return std::string(arg.substr(flag.size() + 1));
  }
  return {};
}

YAML::Node LoadConfigYaml(const std::string& path) {
  if (std::filesystem::is_directory(path)) Fail("{}: cannot open the config file (it is a folder)", path);
  CheckConfigFileSize(path);
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    Fail("{}: cannot open the config file", path);
  } catch (const YAML::DeepRecursion& e) {  // yaml-cpp words it "bad file"
    Fail("{}: nested too deep ({} levels); a config is a map of options a few levels deep", path, e.depth());
  } catch (const YAML::Exception& e) {
    Fail("{}: line {}: {}", path, e.mark.line + 1, e.msg);
  }
  if (!root.IsNull() && !root.IsMap()) Fail("{}: expected a map of options at the top level", path);
  return root;
}

void TakePreset(YAML::Node& root, const std::string& path, const PresetHook& on_preset) {
  if (!on_preset || !root.IsMap() || !root["preset"]) return;
  // A second `preset:` would be left behind as an unknown key once the first is taken.
  bool seen = false;
  for (const auto& entry : root) {
    if (!entry.first.IsScalar() || entry.first.Scalar() != "preset") continue;
    if (seen) Fail("{}: line {}: option 'preset' is given twice", path, entry.first.Mark().line + 1);
    seen = true;
  }
  const YAML::Node node = root["preset"];
  if (!node.IsScalar()) Fail("{}.preset: expected a name", path);
  const std::string name = node.Scalar();
  root.remove("preset");
  on_preset(name, path + ".preset");
}

}  // namespace confmap
