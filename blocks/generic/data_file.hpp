// The JSON object by which a block names a data file: {"type": "csv", "file": "motor.csv",
// ...} (lookup_1d's and lookup_2d's "table", from_file's "data"). The file itself is made
// absolute and checked to be inside the diagram's folder by the loader (parse_diagram.hpp).
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <string>
#include <vector>

#include "framework/core/params.hpp"

namespace blocksim::blocks {

// Rejects, at its place inside `d` (a settings member), a type that is not one of `types`,
// a key other than "type", "file" and `keys`, a value that is not a string (but under a key
// of `lists`), and a missing "file" or key of `required`.
inline void check_data_object(const nlohmann::json& d, const std::vector<std::string>& types,
                              const std::vector<std::string>& keys, const std::vector<std::string>& required,
                              const std::vector<std::string>& lists = {}) {
  std::string choices;
  for (const auto& t : types) choices += (choices.empty() ? "\"" : " or \"") + t + "\"";
  if (!d.contains("type") || !d["type"].is_string() ||
      std::find(types.begin(), types.end(), d["type"].get<std::string>()) == types.end())
    reject_at(d, "/type", "must be " + choices);
  std::vector<std::string> allowed = {"type", "file"};
  allowed.insert(allowed.end(), keys.begin(), keys.end());
  std::string names;
  for (const auto& a : allowed) names += (names.empty() ? "" : ", ") + a;
  auto in = [](const std::vector<std::string>& v, const std::string& k) {
    return std::find(v.begin(), v.end(), k) != v.end();
  };
  for (const auto& [key, v] : d.items()) {
    if (!in(allowed, key))
      reject_at(d, "/" + key, "is not a key of " + d["type"].get<std::string>() + " data (" + names + ")");
    if (!in(lists, key) && !v.is_string()) reject_at(d, "/" + key, "must be a string");
  }
  for (const auto& key : required)
    if (!d.contains(key)) reject_at(d, "/" + key, "must be given");
  if (!d.contains("file")) reject_at(d, "/file", "must be given");
}

}  // namespace blocksim::blocks
