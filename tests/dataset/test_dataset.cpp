// The dataset module: tables, object sets, shards, the build (against direct synthesis), the filter
// (against direct validation) and the object pose (against a closed form).

#include <cctype>
#include <fstream>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "dexsynth/core/error.h"
#include "dexsynth/core/hash.h"
#include "dexsynth/core/random.h"
#include "dexsynth/dataset/build.h"
#include "dexsynth/dataset/dro_export.h"
#include "dexsynth/dataset/filter.h"
#include "dexsynth/dataset/object_set.h"
#include "dexsynth/dataset/stats.h"
#include "dexsynth/dataset/synthesis_table.h"
#include "dexsynth/kinematics/hand_model.h"
#include "dexsynth/sim/scene.h"
#include "dexsynth/sim/sim_object.h"
#include "dexsynth/sim/validator.h"
#include "support/synthesis_option_fields.h"
#include "test_support.h"

namespace dexsynth {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path folder =
      fs::temp_directory_path() / ("dexsynth_test_dataset_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(folder);
  fs::create_directories(folder);
  return folder;
}

// The train / unseen-object split: the count the fraction asks for, each side sorted, every name on one
// side, the same whatever order the names come in, a different one for another seed.
TEST(ObjectSplit, CountsOrderAndSeed) {
  std::vector<std::string> names;
  for (int i = 0; i < 78; ++i) names.push_back("collection+object_" + std::to_string(i));
  const ObjectSplit split = split_objects(names, 0.125, 7);
  EXPECT_EQ(split.validate.size(), 10u);  // round(0.125 x 78) = round(9.75)
  EXPECT_EQ(split.train.size(), 68u);
  EXPECT_TRUE(std::is_sorted(split.train.begin(), split.train.end()));
  EXPECT_TRUE(std::is_sorted(split.validate.begin(), split.validate.end()));
  std::vector<std::string> all = split.train;
  all.insert(all.end(), split.validate.begin(), split.validate.end());
  std::sort(all.begin(), all.end());
  std::vector<std::string> sorted_names = names;
  std::sort(sorted_names.begin(), sorted_names.end());
  EXPECT_EQ(all, sorted_names);
  std::vector<std::string> reversed(names.rbegin(), names.rend());
  EXPECT_EQ(split_objects(reversed, 0.125, 7).validate, split.validate);
  EXPECT_NE(split_objects(names, 0.125, 8).validate, split.validate);
  EXPECT_EQ(split_objects(names, 0.0, 7).validate.size(), 0u);
  EXPECT_EQ(split_objects({"a+b", "a+c"}, 0.01, 7).validate.size(), 1u);  // at least one held out
  EXPECT_EQ(split_objects({"a+b"}, 0.5, 7).validate.size(), 0u);          // and never every object
  EXPECT_THROW(split_objects(names, 1.0, 7), InputError);
  EXPECT_THROW(split_objects({"a+b", "a+b"}, 0.5, 7), InputError);
}

TEST(Table, EveryElementTypeSurvivesAWriteAndRead) {
  const fs::path folder = scratch("table");
  Table table;
  Eigen::MatrixXd Q(3, 2);
  Q << 1, 2, 3, 4, 5, 6.5;
  Eigen::MatrixXi I(2, 3);
  I << 1, -2, 3, 4, 5, -6;
  table.arrays["q"] = Array::from(Q);
  table.arrays["group/ints"] = Array::from(I);
  table.arrays["flags"] = Array::bools({1, 0, 1});
  table.arrays["seeds"] = Array::from(std::vector<std::uint64_t>{0, 18446744073709551615ull, 42});
  table.arrays["names"] = Array::from(std::vector<std::string>{"contactdb+apple", "", "ü"});
  table.arrays["names"].attributes["note"] = "utf-8";
  table.string_attributes["joint_names"] = {{"a", "b"}, false};
  table.set_attribute("hand", "demo");
  table.number_attributes["mass"] = 0.25;
  write_table(folder / "t.h5", table);
  const Table read = read_table(folder / "t.h5");
  EXPECT_EQ(read.at("q").matrix(), Q);
  EXPECT_EQ(read.at("q").rank, 2);
  EXPECT_EQ(read.at("group/ints").i32(), (std::vector<std::int32_t>{1, -2, 3, 4, 5, -6}));
  EXPECT_EQ(read.at("flags").u8(), (std::vector<std::uint8_t>{1, 0, 1}));
  EXPECT_EQ(read.at("seeds").u64()[1], 18446744073709551615ull);
  EXPECT_EQ(read.at("names").text(), (std::vector<std::string>{"contactdb+apple", "", "ü"}));
  EXPECT_EQ(read.at("names").attributes.at("note"), "utf-8");
  EXPECT_EQ(read.string_attributes.at("joint_names").values, (std::vector<std::string>{"a", "b"}));
  EXPECT_FALSE(read.string_attributes.at("joint_names").scalar);
  EXPECT_EQ(read.attribute("hand"), "demo");
  EXPECT_EQ(read.number_attributes.at("mass"), 0.25);
  // No temporary file is left beside it.
  int files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(folder)) ++files;
  EXPECT_EQ(files, 1);
}

TEST(Table, RowsAndAppendKeepTheRowLayout) {
  Eigen::MatrixXd Q(3, 2);
  Q << 1, 2, 3, 4, 5, 6;
  Array array = Array::from(Q);
  const Array picked = array.rows_at({2, 0});
  EXPECT_EQ(picked.f64(), (std::vector<double>{5, 6, 1, 2}));
  EXPECT_THROW(picked.i32(), InputError);  // a float64 column is not read as another type
  EXPECT_THROW(Array(picked).append(Array::from(std::vector<std::int32_t>{1, 2})), InputError);
  array.append(picked);
  EXPECT_EQ(array.rows, 5);
  EXPECT_EQ(array.matrix()(4, 1), 2);
  EXPECT_THROW(array.append(Array::from(std::vector<double>{1.0})), InputError);
  EXPECT_THROW(array.rows_at(std::vector<Eigen::Index>{5}), InputError);  // 5 rows now
}

TEST(Table, AnUnwritableFolderIsAClearErrorAndLeavesNothing) {
  Table table;
  table.arrays["q"] = Array::from(std::vector<double>{1.0});
  EXPECT_THROW(write_table("/proc/dexsynth_cannot_write_here/t.h5", table), InputError);
  EXPECT_THROW(read_table("/nonexistent/t.h5"), InputError);
}

TEST(ObjectSet, BuiltinObjectsAreTwentyFourUniqueParsableShapes) {
  const std::vector<ObjectSource> objects = builtin_objects();
  ASSERT_EQ(objects.size(), 24u);
  std::set<std::string> names;
  for (const ObjectSource& object : objects) {
    EXPECT_NO_THROW(ProceduralShape::parse(object.source)) << object.source;
    EXPECT_EQ(object.name.rfind("builtin+", 0), 0u);
    names.insert(object.name);
  }
  EXPECT_EQ(names.size(), 24u);
  EXPECT_EQ(resolve_objects("builtin:3").size(), 3u);
  EXPECT_THROW(resolve_objects("builtin:25"), InputError);
  EXPECT_THROW(resolve_objects("builtin:x"), InputError);
  EXPECT_THROW(resolve_objects("/no/such/objects"), InputError);
}

TEST(ObjectSet, TheSharedObjectsFolderGivesEveryObjectWithItsCollection) {
  const std::vector<ObjectSource> objects = resolve_objects((testing::shared_assets() / "objects").string());
  EXPECT_EQ(objects.size(), 54u);  // 46 ContactDB-style + 8 YCB (assets/README.md)
  std::set<std::string> names;
  for (const ObjectSource& object : objects) names.insert(object.name);
  EXPECT_TRUE(names.count("contactdb+apple"));
  EXPECT_TRUE(names.count("ycb+banana"));
  EXPECT_TRUE(names.count("contactdb+banana"));
  // An object folder and a mesh inside it name the same object.
  EXPECT_EQ(resolve_objects((testing::shared_assets() / "objects/ycb/banana").string()).front().name,
            "ycb+banana");
  EXPECT_THROW(resolve_objects(std::vector<std::string>{"builtin:2", "sphere:0.03"}),
               InputError);  // same name twice
}

TEST(ObjectSet, AListFileTakesPathsRelativeToItselfSpecsAndComments) {
  const fs::path folder = scratch("list");
  std::ofstream(folder / "objects.txt") << "# two objects\nsphere:0.05\n  builtin:2  # the first two\n";
  const std::vector<ObjectSource> objects = resolve_objects((folder / "objects.txt").string());
  ASSERT_EQ(objects.size(), 3u);
  EXPECT_EQ(objects[0].name, "builtin+sphere_0.05");
  std::ofstream(folder / "bad.txt") << "sphere:0.05\nnot_a_shape:1\n";
  try {
    resolve_objects((folder / "bad.txt").string());
    FAIL() << "expected an error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("line 2"), std::string::npos) << error.what();
  }
}

TEST(Shard, ParseAcceptsIOfNAndRefusesTheRest) {
  const Shard shard = Shard::parse("1/3");
  EXPECT_EQ(shard.index, 1);
  EXPECT_EQ(shard.count, 3);
  EXPECT_TRUE(shard.owns(4));
  EXPECT_FALSE(shard.owns(3));
  for (const char* bad : {"3/3", "1", "/2", "a/2", "1/0", "-1/2"})
    EXPECT_THROW(Shard::parse(bad), InputError) << bad;
}

TEST(ObjectPose, IsTheInverseOfTheBasePoseInTheObjectFrame) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(8);
  q << 0.1, -0.2, 0.3, 0.4, -0.5, 0.6, 0.0, 0.0;
  // X_OB = Trans(x,y,z) Rx Ry Rz (DESIGN.md), built here from angle-axis products.
  const Eigen::Isometry3d X_OB =
      Eigen::Translation3d(0.1, -0.2, 0.3) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()) *
      Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitZ());
  const Eigen::Matrix<double, 7, 1> pose = object_pose_in_base(q);
  const Eigen::Quaterniond quat_BO(pose[3], pose[4], pose[5], pose[6]);
  EXPECT_NEAR(quat_BO.norm(), 1.0, 1e-12);
  EXPECT_GE(pose[3], 0.0);
  const Eigen::Isometry3d X_BO = Eigen::Translation3d(pose.head<3>()) * quat_BO;
  EXPECT_LT(((X_OB * X_BO).matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-12);
}

// The depths synthesis's retries read (SynthesisTarget::prepare_retries) are those of the scene `validate`
// builds from the same object: equal, bit for bit, at seeded hand placements around it, some of them sunk;
// without retries, or with the probes asked for, there is no scene.
TEST(SynthesisTarget, RetriesReadTheDepthsOfTheSceneValidateBuilds) {
  const HandModel hand = HandModel::from_urdf(testing::demo_hand_urdf());
  const std::string spec = "box:0.04,0.06,0.04";
  SynthesisTarget target = load_synthesis_target(spec, "default", 0);
  SynthesisOptions options;
  target.prepare_retries(hand, options);
  const SynthesisObject object = target.view();
  ASSERT_TRUE(object.simulated_depths);
  const SimScene scene = SimScene::build(hand, load_sim_object(spec), Protocol::strict());
  SimData data(scene);
  Random random(5);
  int sunk = 0;
  for (int i = 0; i < 20; ++i) {
    Eigen::VectorXd q = hand.canonical_full_configuration();
    for (int k = 0; k < 3; ++k) q[k] = random.uniform(-0.06, 0.06);
    const SimulatedDepths depths = object.simulated_depths(q);
    const PenetrationDepths expected = penetration_depths(scene, data, q);
    EXPECT_EQ(depths.object, expected.object) << "placement " << i;
    EXPECT_EQ(depths.self, expected.self) << "placement " << i;
    sunk += depths.object > 0.0;
  }
  EXPECT_GT(sunk, 0) << "no placement sinks the hand: the comparison tests nothing";
  options.retry.simulator_depths = false;
  target.prepare_retries(hand, options);
  EXPECT_FALSE(target.view().simulated_depths);
  options.retry.simulator_depths = true;
  options.retry.max_attempts = 1;
  target.prepare_retries(hand, options);
  EXPECT_FALSE(target.view().simulated_depths);
}

// The closing synthesis's retries read (SynthesisTarget::prepare_retries) is that of the strict test
// `validate` runs on the same grasp with its own poses: the same object motion, bit for bit, on synthesised
// demo-hand grasps of a box; without the closing limits there is none.
TEST(SynthesisTarget, RetriesReadTheClosingOfTheTestValidateRuns) {
  const HandModel hand = HandModel::from_urdf(testing::demo_hand_urdf());
  const std::string spec = "box:0.04,0.06,0.04";
  SynthesisTarget target = load_synthesis_target(spec, "default", 0);
  SynthesisOptions options;
  options.num_grasps = 4;
  options.retry.max_attempts = 1;  // the grasps themselves do not matter here
  const SynthesisResult made = synthesize(hand, target.view(), options);
  options.retry.max_attempts = 3;
  target.prepare_retries(hand, options);
  const SynthesisObject object = target.view();
  ASSERT_TRUE(object.simulated_closing);
  const SimScene scene = SimScene::build(hand, load_sim_object(spec), Protocol::strict());
  SimData data(scene);
  int moved = 0;
  for (const SynthesizedGrasp& grasp : made.grasps) {
    const SimulatedClosing closing =
        object.simulated_closing(grasp.q_full, grasp.q_pregrasp, grasp.q_squeeze);
    const ControllerTargets poses{grasp.q_pregrasp, grasp.q_squeeze};
    const GraspResult expected = validate_grasp(scene, data, grasp.q_full, {}, &poses);
    EXPECT_EQ(closing.displacement, expected.closing_displacement);
    EXPECT_EQ(closing.rotation, expected.closing_rotation);
    EXPECT_EQ(closing.failed, !std::isfinite(expected.closing_displacement));
    moved += closing.displacement > 0.0;
  }
  EXPECT_GT(moved, 0) << "no grasp moves the box: the comparison tests nothing";
  options.retry.max_closing_displacement = 0.0;
  target.prepare_retries(hand, options);
  EXPECT_FALSE(target.view().simulated_closing);
  EXPECT_TRUE(target.view().simulated_depths);
}

// A build in chunks gives the grasps of one synthesize() call with the object's seed and the same
// retries.
TEST(Build, ChunksReproduceOneDirectSynthesisAndResumeWithoutDuplicates) {
  const fs::path folder = scratch("build");
  BuildOptions options;
  options.hand_urdf = testing::demo_hand_urdf();
  options.objects = builtin_objects(2);
  options.grasps_per_object = 7;
  options.chunk_size = 3;
  options.seed = 11;
  options.synthesis.threads = 2;
  options.synthesis.explorer.steps = 30;
  const BuildReport report = build_dataset(options, folder);
  ASSERT_TRUE(report.merged);
  EXPECT_EQ(report.chunks_total, 6);
  EXPECT_EQ(report.grasps_written, 14);
  const Table dataset = read_table(folder / "grasps.h5");
  EXPECT_EQ(dataset.at("q").rows, 14);
  EXPECT_EQ(dataset.at("objects/name").text(),
            (std::vector<std::string>{options.objects[0].name, options.objects[1].name}));
  EXPECT_EQ(dataset.at("objects/num_grasps").i32(), (std::vector<std::int32_t>{7, 7}));

  const HandModel hand = HandModel::from_urdf(options.hand_urdf);
  SynthesisOptions direct = options.synthesis;
  direct.num_grasps = 7;
  direct.seed = split_seed(options.seed, fnv1a(options.objects[1].name));
  SynthesisTarget target = load_synthesis_target(options.objects[1].source, "default", direct.seed);
  target.prepare_retries(hand, direct);  // the simulator's checks, as the build's
  const SynthesisResult result = synthesize(hand, target.view(), direct);
  const Eigen::MatrixXd Q = dataset.at("q").matrix();
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(Q.row(7 + i), result.grasps[i].q_full.transpose()) << "grasp " << i;
    EXPECT_EQ(dataset.at("seed").u64()[7 + i], result.grasps[i].seed);
  }

  // A lost chunk is made again, the others are kept, and the file is the same.
  const std::vector<double> before = dataset.at("q").f64();
  fs::remove(chunk_path(folder, 1, options.objects[1].name, 1));
  fs::remove(folder / "grasps.h5");
  const BuildReport resumed = build_dataset(options, folder);
  EXPECT_EQ(resumed.chunks_present, 5);
  EXPECT_EQ(resumed.chunks_written, 1);
  EXPECT_EQ(read_table(folder / "grasps.h5").at("q").f64(), before);

  // Other settings in the same folder are refused, naming the field.
  options.seed = 12;
  try {
    build_dataset(options, folder);
    FAIL() << "expected an error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("'seed'"), std::string::npos) << error.what();
  }
}

// Any synthesis option changed alone, every field of the options JSON in turn (so a field added later is
// covered too), makes a resumed build refuse the folder, naming the field.
TEST(Build, ResumeRefusesAnySynthesisOptionChangedAlone) {
  const fs::path folder = scratch("build_settings");
  BuildOptions options;
  options.hand_urdf = testing::demo_hand_urdf();
  options.objects = builtin_objects(1);
  options.grasps_per_object = 1;
  options.synthesis.explorer.steps = 5;
  options.synthesis.palm = PalmConstraint{};
  options.synthesis.table = TableConstraint{Eigen::Vector3d::UnitZ(), -0.5};
  options.synthesis.ipopt.string_options["linear_solver"] = "mumps";
  options.synthesis.ipopt.numeric_options["bound_push"] = 1e-3;
  options.synthesis.ipopt.integer_options["max_soc"] = 2;
  ASSERT_TRUE(build_dataset(options, folder).merged);
  const nlohmann::json original = nlohmann::json::parse(synthesis_options_json(options.synthesis));
  int refused = 0;
  testing::for_each_changed_synthesis_option(
      original, [&](const std::string& pointer, const nlohmann::json& changed) {
        SCOPED_TRACE(pointer);
        BuildOptions other = options;
        other.synthesis = synthesis_options_from_json(changed.dump());
        other.synthesis.threads = options.synthesis.threads;
        const std::string field = "synthesis." + pointer.substr(1, pointer.find('/', 1) - 1);
        try {
          build_dataset(other, folder);
          ADD_FAILURE() << "a build with " << pointer << " changed resumed the folder";
        } catch (const InputError& error) {
          EXPECT_NE(std::string(error.what()).find(field), std::string::npos) << error.what();
          ++refused;
        }
      });
  EXPECT_EQ(refused, static_cast<int>(original.flatten().size()));
}

// Temporaries a killed process left ("<name>.tmp-<host>-<pid>-<n>") are removed when a run resumes; those of
// live processes and of other hosts (an MPI run on a shared folder) are kept.
TEST(Build, ResumeRemovesTheTemporariesOfDeadProcessesOnly) {
  const fs::path folder = scratch("stale");
  BuildOptions options;
  options.hand_urdf = testing::demo_hand_urdf();
  options.objects = builtin_objects(1);
  options.grasps_per_object = 2;
  options.synthesis.explorer.steps = 10;
  build_dataset(options, folder);
  char buffer[256] = {};
  ASSERT_EQ(gethostname(buffer, sizeof(buffer) - 1), 0);
  std::string host(buffer);
  for (char& c : host)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_') c = '_';
  const pid_t child = fork();
  if (child == 0) _exit(0);
  ASSERT_GT(child, 0);
  waitpid(child, nullptr, 0);  // a pid whose process is gone
  const fs::path chunk = chunk_path(folder, 0, options.objects[0].name, 0);
  const fs::path dead = chunk.string() + ".tmp-" + host + "-" + std::to_string(child) + "-3",
                 live = chunk.string() + ".tmp-" + host + "-" + std::to_string(getpid()) + "-4",
                 elsewhere = chunk.string() + ".tmp-another_host-" + std::to_string(child) + "-5";
  for (const fs::path& path : {dead, live, elsewhere}) std::ofstream(path) << "partial";
  build_dataset(options, folder);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(elsewhere));
  std::ifstream log(folder / "log.txt");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("left by a process that is gone"), std::string::npos);
}

TEST(Build, AnObjectThatFailsToLoadIsSkippedWithItsReason) {
  const fs::path folder = scratch("broken");
  std::ofstream(folder / "broken.stl") << "solid broken\nthis is not an STL file\n";
  BuildOptions options;
  options.hand_urdf = testing::demo_hand_urdf();
  options.objects = resolve_objects(std::vector<std::string>{(folder / "broken.stl").string(), "builtin:1"});
  options.grasps_per_object = 2;
  options.synthesis.explorer.steps = 10;
  const BuildReport report = build_dataset(options, folder / "out");
  ASSERT_EQ(report.failed_objects.size(), 1u);
  ASSERT_TRUE(report.merged);
  const Table dataset = read_table(folder / "out/grasps.h5");
  EXPECT_EQ(dataset.at("q").rows, 2);
  EXPECT_EQ(dataset.at("objects/status").text()[0].rfind("failed: ", 0), 0u);
  EXPECT_EQ(dataset.at("objects/status").text()[1], "ok");
  std::ifstream log(folder / "out/log.txt");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("skipped"), std::string::npos);
}

// The filter keeps exactly the rows validate_batch passes, with its results.
TEST(Filter, KeepsWhatTheValidatorPassesWithItsResults) {
  const fs::path folder = scratch("filter");
  BuildOptions options;
  options.hand_urdf = testing::demo_hand_urdf();
  options.objects = resolve_objects(std::vector<std::string>{"cylinder:0.025,0.08", "sphere:0.2"});
  options.grasps_per_object = 6;
  options.synthesis.explorer.steps = 60;
  ASSERT_TRUE(build_dataset(options, folder).merged);
  FilterOptions filter;
  filter.part_size = 4;
  const FilterReport report = filter_dataset(folder / "grasps.h5", folder / "kept.h5", filter);
  ASSERT_TRUE(report.merged);
  EXPECT_EQ(report.tested, 12);

  const Table input = read_table(folder / "grasps.h5"), kept = read_table(folder / "kept.h5");
  const HandModel hand = HandModel::from_urdf(options.hand_urdf);
  std::vector<Eigen::Index> expected_rows;
  std::vector<double> expected_distance;
  for (int o = 0; o < 2; ++o) {
    const SimScene scene = SimScene::build(hand, load_sim_object(options.objects[o].source), filter.protocol);
    const Eigen::MatrixXd Q = input.at("q").matrix().middleRows(6 * o, 6);
    const std::vector<GraspResult> results = validate_batch(scene, Q, filter.validate);
    for (int i = 0; i < 6; ++i)
      if (results[i].filter_success) {
        expected_rows.push_back(6 * o + i);
        expected_distance.push_back(results[i].final_distance);
      }
  }
  const std::vector<std::int32_t>& source_row = kept.at("source_row").i32();
  ASSERT_EQ(source_row.size(), expected_rows.size());
  for (size_t i = 0; i < expected_rows.size(); ++i) {
    EXPECT_EQ(source_row[i], expected_rows[i]);
    EXPECT_EQ(kept.at("paper/final_distance").f64()[i], expected_distance[i]);
    EXPECT_EQ(kept.at("q").matrix().row(static_cast<Eigen::Index>(i)),
              input.at("q").matrix().row(expected_rows[i]));
  }
  EXPECT_EQ(kept.at("objects/paper_tested").i32(), (std::vector<std::int32_t>{6, 6}));
  EXPECT_EQ(kept.at("object_pose_in_base").cols, 7);
  // The sphere of 20 cm radius is far bigger than the demo hand: none of its grasps may pass.
  EXPECT_EQ(kept.at("objects/paper_kept").i32()[1], 0);

  const DatasetStats stats = dataset_stats(kept);
  EXPECT_EQ(stats.total.protocols.at("paper").tested, 12);
  EXPECT_EQ(stats.total.protocols.at("paper").kept, static_cast<long>(expected_rows.size()));

  // A resumed filter with another controller setting would mix verdicts: refused, naming it; another --keep
  // only merges the same parts again.
  FilterOptions other = filter;
  other.validate.controller.min_score = 0.5;
  try {
    filter_dataset(folder / "grasps.h5", folder / "kept.h5", other);
    ADD_FAILURE() << "a filter with another controller min_score resumed the parts";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("controller.min_score"), std::string::npos) << error.what();
  }
  FilterOptions all = filter;
  all.keep = KeepRows::kAll;
  EXPECT_EQ(filter_dataset(folder / "grasps.h5", folder / "kept.h5", all).kept, 12);
}

}  // namespace
}  // namespace dexsynth
