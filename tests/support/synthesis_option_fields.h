#pragma once
// for_each_changed_field over the synthesis options' JSON: a change is kept only where the options reader
// accepts it, and enumerated fields take another of their names.

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dexsynth/core/error.h"
#include "dexsynth/solver/options_json.h"
#include "support/json_fields.h"

namespace dexsynth::testing {

/// The names of every enumerated synthesis option (solver, Ipopt's Hessian and linear solver).
inline const std::vector<std::string> kSynthesisOptionWords = {
    "ipopt", "nlopt", "explore-only", "gauss-newton", "limited-memory", "dense-ldl", "mumps"};

inline void for_each_changed_synthesis_option(
    const nlohmann::json& json, const std::function<void(const std::string&, const nlohmann::json&)>& visit) {
  const auto readable = [](const nlohmann::json& changed) {
    try {
      synthesis_options_from_json(changed.dump());
      return true;
    } catch (const InputError&) {
      return false;
    }
  };
  for_each_changed_field(json, visit, readable, kSynthesisOptionWords);
}

}  // namespace dexsynth::testing
