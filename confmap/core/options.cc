#include "confmap/core/options.h"

#include <algorithm>
#include <cstring>

namespace confmap {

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

std::string FindConfigArgument(int argc, const char* const* argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--config") == 0 && i + 1 < argc) return argv[i + 1];
    if (std::strncmp(argv[i], "--config=", 9) == 0) return argv[i] + 9;
  }
  return {};
}

}  // namespace confmap
