#pragma once
// Every field of an options JSON, one at a time: tests change each leaf and check that the change is read
// back and refused on resume, so that a field added later is covered without editing the test.

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace dexsynth::testing {

/// Calls `visit(pointer, changed)` once per leaf of `json` (nlohmann's flatten): `changed` is `json` with
/// that leaf alone altered (a number +1.5 or +1, a boolean negated, a string suffixed, or replaced by the
/// first of `alternatives` that differs, when `accept` refuses the suffixed one; an empty array or object
/// given one element). A leaf for which `accept` refuses every change is not visited: callers compare the
/// number of visits with the number of leaves.
inline void for_each_changed_field(
    const nlohmann::json& json, const std::function<void(const std::string&, const nlohmann::json&)>& visit,
    const std::function<bool(const nlohmann::json&)>& accept = {},
    const std::vector<std::string>& alternatives = {}) {
  const nlohmann::json flat = json.flatten();
  for (const auto& [pointer, value] : flat.items()) {
    std::vector<nlohmann::json> candidates;
    if (value.is_boolean()) {
      candidates.push_back(!value.get<bool>());
    } else if (value.is_number_integer()) {
      candidates.push_back(value.get<long long>() + 1);
    } else if (value.is_number()) {
      candidates.push_back(value.get<double>() + 1.5);
    } else if (value.is_string()) {
      candidates.push_back(value.get<std::string>() + "_changed");
      for (const std::string& word : alternatives)
        if (word != value.get<std::string>()) candidates.push_back(word);
    } else {
      // An empty array or object (flatten's null): given one element, of the first type accepted.
      const nlohmann::json::json_pointer where(pointer);
      if (json.at(where).is_array())
        candidates = {nlohmann::json::array({nlohmann::json::array({0.5})}), nlohmann::json::array({0.5}),
                      nlohmann::json::array({"x"})};
      else
        candidates = {{{"dexsynth_test", "x"}}, {{"dexsynth_test", 1.5}}, {{"dexsynth_test", 1}}};
    }
    for (const nlohmann::json& candidate : candidates) {
      nlohmann::json changed = json;  // not unflatten(): it turns empty arrays and objects into nulls
      changed[nlohmann::json::json_pointer(pointer)] = candidate;
      if (accept && !accept(changed)) continue;
      visit(pointer, changed);
      break;
    }
  }
}

}  // namespace dexsynth::testing
