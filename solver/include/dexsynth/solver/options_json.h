#pragma once
// The synthesis options as JSON, in one place: what grasp files record and what a resumed dataset run
// compares. Every field of SynthesisOptions and of the structs it holds is written (a field added to any of
// them breaks the build of options_json.cpp until it is written too), except those that do not decide a
// grasp's bytes: num_grasps, seed and first_index (set per run or chunk, recorded beside) and threads.

#include <string>

#include "dexsynth/solver/synthesis.h"

namespace dexsynth {

/// A JSON object text of `options` (see the file comment).
std::string synthesis_options_json(const SynthesisOptions& options);

/// The inverse of synthesis_options_json: options from such a text, with num_grasps, seed, first_index and
/// threads left at their defaults. Throws InputError naming the field that is missing or of the wrong type.
SynthesisOptions synthesis_options_from_json(const std::string& text);

}  // namespace dexsynth
