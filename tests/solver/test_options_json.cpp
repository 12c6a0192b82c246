// The synthesis options' JSON (what grasp files record and resumed runs compare): a round trip, every field
// read back when changed, and clear errors for missing or mistyped fields.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "dexsynth/core/error.h"
#include "dexsynth/solver/options_json.h"
#include "support/synthesis_option_fields.h"

namespace dexsynth {
namespace {

// Options with every optional part present, so that every field has a leaf in the JSON.
SynthesisOptions full_options() {
  SynthesisOptions options;
  options.palm = PalmConstraint{Eigen::Vector3d(0, 0.6, -0.8), 25.0};
  options.table = TableConstraint{Eigen::Vector3d::UnitZ(), -0.01};
  options.ipopt.string_options["linear_solver"] = "mumps";
  options.ipopt.numeric_options["bound_push"] = 1e-3;
  options.ipopt.integer_options["max_soc"] = 2;
  options.initial_q_full = {Eigen::VectorXd::LinSpaced(4, 0.0, 0.3)};
  options.contact_file = "contacts.json";
  return options;
}

TEST(OptionsJson, RoundTripIsExact) {
  for (const SynthesisOptions& options : {SynthesisOptions{}, full_options()}) {
    const std::string text = synthesis_options_json(options);
    EXPECT_EQ(synthesis_options_json(synthesis_options_from_json(text)), text);
  }
  const SynthesisOptions read = synthesis_options_from_json(synthesis_options_json(full_options()));
  ASSERT_TRUE(read.palm && read.table);
  EXPECT_EQ(read.palm->direction_W, Eigen::Vector3d(0, 0.6, -0.8));
  EXPECT_EQ(read.table->offset, -0.01);
  ASSERT_EQ(read.initial_q_full.size(), 1u);
  EXPECT_EQ(read.initial_q_full[0], Eigen::VectorXd::LinSpaced(4, 0.0, 0.3));
}

// Each field, changed alone, comes back changed: nothing written is dropped on reading, so a run with any
// other value compares unequal (dataset build's resume test checks the refusal itself).
TEST(OptionsJson, EveryFieldChangedAloneIsReadBack) {
  const nlohmann::json original = nlohmann::json::parse(synthesis_options_json(full_options()));
  int fields = 0;
  testing::for_each_changed_synthesis_option(
      original, [&](const std::string& pointer, const nlohmann::json& changed) {
        SCOPED_TRACE(pointer);
        const nlohmann::json read =
            nlohmann::json::parse(synthesis_options_json(synthesis_options_from_json(changed.dump())));
        EXPECT_EQ(read, changed);
        EXPECT_NE(read, original);
        ++fields;
      });
  // Ipopt's Hessian choice and damping and NLopt's tolerances and time limit among them.
  for (const char* pointer :
       {"/ipopt/hessian", "/ipopt/gauss_newton_damping", "/ipopt/max_seconds", "/nlopt/relative_x_tolerance",
        "/nlopt/relative_f_tolerance", "/nlopt/max_seconds"})
    EXPECT_TRUE(original.contains(nlohmann::json::json_pointer(pointer))) << pointer;
  EXPECT_EQ(fields, static_cast<int>(original.flatten().size()));
}

TEST(OptionsJson, MissingOrMistypedFieldsAreNamed) {
  nlohmann::json json = nlohmann::json::parse(synthesis_options_json(SynthesisOptions{}));
  json["ipopt"].erase("gauss_newton_damping");
  try {
    synthesis_options_from_json(json.dump());
    FAIL() << "expected an error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("synthesis.ipopt.gauss_newton_damping"), std::string::npos)
        << error.what();
  }
  json = nlohmann::json::parse(synthesis_options_json(SynthesisOptions{}));
  json["explorer"]["steps"] = "many";
  EXPECT_THROW(synthesis_options_from_json(json.dump()), InputError);
  json = nlohmann::json::parse(synthesis_options_json(SynthesisOptions{}));
  json["solver"] = "gradient-descent";
  EXPECT_THROW(synthesis_options_from_json(json.dump()), InputError);
  EXPECT_THROW(synthesis_options_from_json("{not json"), InputError);
}

}  // namespace
}  // namespace dexsynth
