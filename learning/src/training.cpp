#include "dexsynth/learning/training.h"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <system_error>
#include <utility>

#include "dexsynth/core/error.h"
#include "dexsynth/core/hash.h"
#include "dexsynth/core/random.h"

namespace dexsynth::learning {

torch::Tensor multilaterate(const torch::Tensor& distances, const torch::Tensor& object) {
  require_input(distances.dim() == 3 && object.dim() == 3 && object.size(2) == 3 &&
                    distances.size(0) == object.size(0) && distances.size(2) == object.size(1),
                "multilaterate: distances must be (B, N_R, N_O) and the object cloud (B, N_O, 3)");
  const torch::Tensor centre = object.mean(1, /*keepdim=*/true);
  const torch::Tensor A = -2.0 * (object - centre);             // (B, N_O, 3)
  const torch::Tensor squared_norms = object.square().sum(-1);  // (B, N_O)
  const torch::Tensor d2 = distances.square();                  // (B, N_R, N_O)
  const torch::Tensor b = d2 - d2.mean(-1, /*keepdim=*/true) - squared_norms.unsqueeze(1) +
                          squared_norms.mean(-1, /*keepdim=*/true).unsqueeze(1);  // (B, N_R, N_O)
  const torch::Tensor At = A.transpose(1, 2);                                     // (B, 3, N_O)
  const torch::Tensor solution =
      torch::linalg_solve(torch::matmul(At, A), torch::matmul(At, b.transpose(1, 2)));
  return solution.transpose(1, 2);  // (B, N_R, 3)
}

LinkPoses fit_link_poses(const LinkPointGroups& groups, const torch::Tensor& points_W) {
  require_input(points_W.dim() == 3 && points_W.size(2) == 3, "fit_link_poses: points must be (B, N, 3)");
  std::vector<torch::Tensor> rotations, translations;
  for (size_t l = 0; l < groups.links.size(); ++l) {
    const torch::Tensor p_L = groups.p_L[l].to(points_W.device(), points_W.scalar_type());  // (n, 3)
    const torch::Tensor q_W = points_W.index_select(1, groups.point_indices[l].to(points_W.device()));
    const torch::Tensor p_mean = p_L.mean(0), q_mean = q_W.mean(1);  // (3), (B, 3)
    const torch::Tensor H = torch::einsum("nc,bnd->bcd", {p_L - p_mean, q_W - q_mean.unsqueeze(1)});
    const auto [U, S, Vh] = torch::linalg_svd(H, /*full_matrices=*/false);
    const torch::Tensor V = Vh.transpose(1, 2);
    // A reflection (det -1) is turned into the nearest rotation by flipping the weakest direction.
    const torch::Tensor sign = torch::sign(torch::det(torch::matmul(V, U.transpose(1, 2)))).detach();
    const torch::Tensor flip = torch::stack({torch::ones_like(sign), torch::ones_like(sign), sign}, -1);
    const torch::Tensor R = torch::matmul(V * flip.unsqueeze(1), U.transpose(1, 2));  // (B, 3, 3)
    rotations.push_back(R);
    translations.push_back(q_mean - torch::matmul(R, p_mean).squeeze(-1));
  }
  return {torch::stack(rotations, 1), torch::stack(translations, 1)};
}

DroLosses dro_losses(const DroNetOutput& output, const TrainingBatch& batch, const LinkPointGroups& groups,
                     const LossWeights& weights) {
  const torch::Device device = output.matrix.device();
  DroLosses losses;
  const torch::Tensor zero = torch::zeros({}, output.matrix.options());
  losses.l1 = (output.matrix - batch.target_matrix.to(device)).abs().mean();
  losses.kl = output.mu.defined()
                  ? (-0.5 * (1 + output.logvar - output.mu.square() - output.logvar.exp()).sum(-1)).mean()
                  : zero;
  losses.se3 = zero;
  losses.depth = zero;
  if (weights.se3 > 0 || weights.depth > 0) {
    const torch::Tensor object = batch.object.to(device);
    const torch::Tensor points = multilaterate(output.matrix, object);
    if (weights.se3 > 0 && !groups.links.empty()) {
      const LinkPoses poses = fit_link_poses(groups, points);
      losses.se3 = (poses.translations - batch.link_translations.to(device)).square().sum(-1).mean() +
                   (poses.rotations - batch.link_rotations.to(device)).square().sum({-2, -1}).mean();
    }
    if (weights.depth > 0) {
      const torch::Tensor nearest =
          torch::cdist(points.detach(), object, 2.0, /*donot_use_mm=*/2).argmin(-1);  // (B, N_R)
      const auto gather = [&](const torch::Tensor& values) {
        return values.gather(1, nearest.unsqueeze(-1).expand({-1, -1, 3}));
      };
      const torch::Tensor inside =
          ((gather(object) - points) * gather(batch.object_normals.to(device))).sum(-1);
      losses.depth = torch::relu(inside).mean();
    }
  }
  losses.total = weights.l1 * losses.l1 + weights.kl * losses.kl + weights.se3 * losses.se3 +
                 weights.depth * losses.depth;
  return losses;
}

// ---------------------------------------------------------------------------------------------------
// Model files: every field of ModelInfo as a string under "info/NAME", so that a resumed run can name the
// first field that differs and a file stays readable across versions of these structs.

namespace {

constexpr const char* kFormat = "dexsynth-dro-net 1";

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}
std::string list(const std::vector<int64_t>& values) {
  std::string out;
  for (size_t i = 0; i < values.size(); ++i) out += (i ? "," : "") + std::to_string(values[i]);
  return out;
}

using Fields = std::vector<std::pair<std::string, std::string>>;

// Fields that must agree for a run to resume (config, data, training), in a fixed order.
Fields run_fields(const ModelInfo& info) {
  const DroNetConfig& c = info.config;
  const TrainingDataOptions& d = info.data;
  const TrainOptions& t = info.train;
  return {
      {"config.points", std::to_string(c.points)},
      {"config.neighbours", std::to_string(c.neighbours)},
      {"config.edge_channels", list(c.edge_channels)},
      {"config.embedding", std::to_string(c.embedding)},
      {"config.heads", std::to_string(c.heads)},
      {"config.feedforward", std::to_string(c.feedforward)},
      {"config.latent", std::to_string(c.latent)},
      {"config.cvae_hidden", std::to_string(c.cvae_hidden)},
      {"config.kernel_hidden", list(c.kernel_hidden)},
      {"config.blocks", std::to_string(c.blocks)},
      {"config.center_robot", c.center_robot ? "1" : "0"},
      {"data.points", std::to_string(d.points)},
      {"data.object_samples", std::to_string(d.object_samples)},
      {"data.object_noise", number(d.object_noise)},
      {"data.object_cloud", to_string(d.object_cloud)},
      {"data.max_initial_rotation", number(d.max_initial_rotation)},
      {"data.initial_joint_fraction", number(d.initial_joint_fraction)},
      {"data.validate_fraction", number(d.validate_fraction)},
      {"data.split_seed", std::to_string(d.split_seed)},
      {"data.q_dataset", d.q_dataset},
      {"data.seed", std::to_string(d.seed)},
      {"train.batch_size", std::to_string(t.batch_size)},
      {"train.learning_rate", number(t.learning_rate)},
      {"train.weights.l1", number(t.weights.l1)},
      {"train.weights.kl", number(t.weights.kl)},
      {"train.weights.se3", number(t.weights.se3)},
      {"train.weights.depth", number(t.weights.depth)},
      {"train.seed", std::to_string(t.seed)},
      {"train.validation_grasps", std::to_string(t.validation_grasps)},
      {"hand", info.hand_name},
      {"train_grasps", std::to_string(info.train_grasps)},
  };
}

Fields all_fields(const ModelInfo& info) {
  Fields fields = run_fields(info);
  fields.emplace_back("step", std::to_string(info.step));
  std::string unseen;
  for (const std::string& name : info.validate_objects) unseen += (unseen.empty() ? "" : "\n") + name;
  fields.emplace_back("validate_objects", unseen);
  return fields;
}

void write_info(torch::serialize::OutputArchive& archive, const ModelInfo& info) {
  archive.write("format", c10::IValue(std::string(kFormat)));
  for (const auto& [name, value] : all_fields(info)) archive.write("info/" + name, c10::IValue(value));
}

std::map<std::string, std::string> read_fields(torch::serialize::InputArchive& archive,
                                               const std::string& where) {
  c10::IValue format;
  require_input(archive.try_read("format", format) && format.isString() && format.toStringRef() == kFormat,
                where + ": not a dexsynth D(R,O) network file (no 'format' = '" + kFormat + "')");
  std::map<std::string, std::string> fields;
  for (const auto& entry : all_fields(ModelInfo{})) {
    c10::IValue value;
    require_input(archive.try_read("info/" + entry.first, value) && value.isString(),
                  where + ": field 'info/" + entry.first + "' is missing or not a string");
    fields[entry.first] = value.toStringRef();
  }
  return fields;
}

// `text` (field `name`'s value, or one item of it) as a number of type T.
template <typename T>
T parse_number(const std::string& text, const std::string& name, const std::string& where) {
  std::istringstream in(text);
  T value{};
  in >> value;
  require_input(!in.fail() && (in >> std::ws).eof(),
                where + ": field 'info/" + name + "' = '" + text + "' is not a number");
  return value;
}

template <typename T>
T parse(const std::map<std::string, std::string>& fields, const std::string& name, const std::string& where) {
  return parse_number<T>(fields.at(name), name, where);
}

std::vector<int64_t> parse_list(const std::map<std::string, std::string>& fields, const std::string& name,
                                const std::string& where) {
  std::vector<int64_t> values;
  std::stringstream in(fields.at(name));
  for (std::string item; std::getline(in, item, ',');)
    values.push_back(parse_number<int64_t>(item, name, where));
  return values;
}

ModelInfo info_from_fields(const std::map<std::string, std::string>& f, const std::string& where) {
  ModelInfo info;
  DroNetConfig& c = info.config;
  c.points = parse<int64_t>(f, "config.points", where);
  c.neighbours = parse<int64_t>(f, "config.neighbours", where);
  c.edge_channels = parse_list(f, "config.edge_channels", where);
  c.embedding = parse<int64_t>(f, "config.embedding", where);
  c.heads = parse<int64_t>(f, "config.heads", where);
  c.feedforward = parse<int64_t>(f, "config.feedforward", where);
  c.latent = parse<int64_t>(f, "config.latent", where);
  c.cvae_hidden = parse<int64_t>(f, "config.cvae_hidden", where);
  c.kernel_hidden = parse_list(f, "config.kernel_hidden", where);
  c.blocks = parse<int64_t>(f, "config.blocks", where);
  c.center_robot = parse<int>(f, "config.center_robot", where) != 0;
  TrainingDataOptions& d = info.data;
  d.points = parse<int>(f, "data.points", where);
  d.object_samples = parse<int>(f, "data.object_samples", where);
  d.object_noise = parse<double>(f, "data.object_noise", where);
  d.object_cloud =
      object_cloud_from_string(f.at("data.object_cloud"), where + ": field 'info/data.object_cloud'");
  d.max_initial_rotation = parse<double>(f, "data.max_initial_rotation", where);
  d.initial_joint_fraction = parse<double>(f, "data.initial_joint_fraction", where);
  d.validate_fraction = parse<double>(f, "data.validate_fraction", where);
  d.split_seed = parse<std::uint64_t>(f, "data.split_seed", where);
  d.q_dataset = f.at("data.q_dataset");
  d.seed = parse<std::uint64_t>(f, "data.seed", where);
  TrainOptions& t = info.train;
  t.batch_size = parse<int64_t>(f, "train.batch_size", where);
  t.learning_rate = parse<double>(f, "train.learning_rate", where);
  t.weights.l1 = parse<double>(f, "train.weights.l1", where);
  t.weights.kl = parse<double>(f, "train.weights.kl", where);
  t.weights.se3 = parse<double>(f, "train.weights.se3", where);
  t.weights.depth = parse<double>(f, "train.weights.depth", where);
  t.seed = parse<std::uint64_t>(f, "train.seed", where);
  t.validation_grasps = parse<int64_t>(f, "train.validation_grasps", where);
  info.hand_name = f.at("hand");
  info.train_grasps = parse<int64_t>(f, "train_grasps", where);
  info.step = parse<int64_t>(f, "step", where);
  std::stringstream unseen(f.at("validate_objects"));
  for (std::string name; std::getline(unseen, name);) info.validate_objects.push_back(name);
  try {
    c.validate();
    d.validate();
  } catch (const InputError& error) {
    throw InputError(where + ": " + error.what());
  }
  return info;
}

torch::serialize::InputArchive open_archive(const std::filesystem::path& path) {
  require_input(std::filesystem::is_regular_file(path), "model file " + path.string() + " does not exist");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path.string());
  } catch (const c10::Error& error) {
    throw InputError("model file " + path.string() + ": not a torch archive (" +
                     std::string(error.what_without_backtrace()) + ")");
  }
  return archive;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Trainer

DroTrainer::DroTrainer(const DroTrainingSet& data, const DroNetConfig& config, const TrainOptions& options)
    : data_(data), config_(config), options_(options) {
  config_.validate();
  require_input(options_.batch_size > 0, "training: batch_size must be > 0");
  require_input(std::isfinite(options_.learning_rate) && options_.learning_rate > 0,
                "training: learning_rate must be finite and > 0");
  require_input(data_.options().points == config_.points,
                "training: the data has clouds of " + std::to_string(data_.options().points) +
                    " points, the network takes " + std::to_string(config_.points));
  require_input(!data_.train_examples().empty(), "training: no grasp lies on a train object");
  torch::manual_seed(options_.seed);
  model_ = DroNet(config_);
  optimizer_ = std::make_unique<torch::optim::Adam>(model_->parameters(),
                                                    torch::optim::AdamOptions(options_.learning_rate));
  const std::vector<int>& pool =
      data_.validate_examples().empty() ? data_.train_examples() : data_.validate_examples();
  const int64_t count = std::min<int64_t>(options_.validation_grasps, static_cast<int64_t>(pool.size()));
  for (int64_t k = 0; k < count; ++k)  // spread over the pool, so every unseen object has its share
    validation_examples_.push_back(pool[static_cast<size_t>(k * static_cast<int64_t>(pool.size()) / count)]);
}

std::vector<int> DroTrainer::batch_examples(int64_t step, int64_t& epoch) const {
  const std::vector<int>& train = data_.train_examples();
  const int64_t n = static_cast<int64_t>(train.size());
  std::vector<int> examples;
  int64_t cached_epoch = -1;
  std::vector<int> order;
  for (int64_t k = 0; k < options_.batch_size; ++k) {
    const int64_t position = step * options_.batch_size + k;
    const int64_t e = position / n;
    if (k == 0) epoch = e;
    if (e != cached_epoch) {  // the epoch's permutation: Fisher-Yates from (seed, epoch)
      order = train;
      Random random(split_seed(options_.seed, 0x5eed0000ULL + static_cast<std::uint64_t>(e)));
      for (int64_t i = n - 1; i > 0; --i)
        std::swap(order[static_cast<size_t>(i)], order[random.index(static_cast<std::uint64_t>(i + 1))]);
      cached_epoch = e;
    }
    examples.push_back(order[static_cast<size_t>(position % n)]);
  }
  return examples;
}

StepRecord DroTrainer::step() {
  StepRecord record;
  const std::vector<int> examples = batch_examples(step_, record.epoch);
  const TrainingBatch batch = data_.batch(
      examples, split_seed(options_.seed, 0xda7a0000ULL + static_cast<std::uint64_t>(record.epoch)));
  const torch::Device device = model_->parameters().front().device();
  model_->train();
  torch::manual_seed(split_seed(options_.seed, static_cast<std::uint64_t>(step_)));
  const DroNetOutput output =
      model_->forward(batch.robot.to(device), batch.object.to(device), batch.target_robot.to(device));
  const DroLosses losses = dro_losses(output, batch, data_.link_groups(), options_.weights);
  optimizer_->zero_grad();
  bool finite = std::isfinite(losses.total.item<double>());
  if (finite) {
    losses.total.backward();
    for (const torch::Tensor& parameter : model_->parameters())
      if (parameter.grad().defined() && !torch::isfinite(parameter.grad()).all().item<bool>()) finite = false;
  }
  if (finite) optimizer_->step();
  ++step_;
  record.step = step_;
  record.skipped = !finite;
  record.total = losses.total.item<double>();
  record.l1 = losses.l1.item<double>();
  record.kl = losses.kl.item<double>();
  record.se3 = losses.se3.item<double>();
  record.depth = losses.depth.item<double>();
  return record;
}

Evaluation DroTrainer::evaluate() {
  Evaluation evaluation;
  if (validation_examples_.empty()) return evaluation;
  torch::NoGradGuard no_grad;
  model_->eval();
  const torch::Device device = model_->parameters().front().device();
  const TrainingBatch batch = data_.batch(validation_examples_, split_seed(options_.seed, 0xe7a10000ULL));
  // The CVAE draws its noise from the global generator: seeded, so evaluations compare across steps.
  torch::manual_seed(split_seed(options_.seed, 0xe7a1e7a1ULL));
  const DroNetOutput posterior =
      model_->forward(batch.robot.to(device), batch.object.to(device), batch.target_robot.to(device));
  const DroLosses losses = dro_losses(posterior, batch, data_.link_groups(), options_.weights);
  const DroNetOutput prior =
      model_->forward(batch.robot.to(device), batch.object.to(device), {}, options_.seed);
  evaluation.total = losses.total.item<double>();
  evaluation.l1 = losses.l1.item<double>();
  evaluation.kl = losses.kl.item<double>();
  evaluation.se3 = losses.se3.item<double>();
  evaluation.depth = losses.depth.item<double>();
  evaluation.prior_l1 = (prior.matrix - batch.target_matrix.to(device)).abs().mean().item<double>();
  evaluation.grasps = static_cast<int64_t>(validation_examples_.size());
  model_->train();
  return evaluation;
}

ModelInfo DroTrainer::info() const {
  ModelInfo info;
  info.config = config_;
  info.data = data_.options();
  info.train = options_;
  info.hand_name = data_.hand().name();
  info.step = step_;
  info.train_grasps = static_cast<int64_t>(data_.train_examples().size());
  info.validate_objects = data_.split().validate;
  return info;
}

void DroTrainer::save(const std::filesystem::path& path, bool with_optimizer) const {
  torch::serialize::OutputArchive archive, model_archive, optimizer_archive;
  write_info(archive, info());
  model_->save(model_archive);
  archive.write("model", model_archive);
  if (with_optimizer) {
    optimizer_->save(optimizer_archive);
    archive.write("optimizer", optimizer_archive);
  }
  const std::filesystem::path temporary = path.string() + ".tmp";
  try {
    archive.save_to(temporary.string());
  } catch (const c10::Error& error) {
    throw InputError("model file " + path.string() + ": cannot be written (" +
                     std::string(error.what_without_backtrace()) + ")");
  }
  std::error_code failed;
  std::filesystem::rename(temporary, path, failed);
  require_input(!failed,
                "model file " + path.string() + ": cannot be renamed into place (" + failed.message() + ")");
}

void DroTrainer::resume(const std::filesystem::path& path) {
  const std::string where = "model file " + path.string();
  torch::serialize::InputArchive archive = open_archive(path);
  const std::map<std::string, std::string> stored = read_fields(archive, where);
  for (const auto& [name, value] : run_fields(info())) {
    require_input(stored.at(name) == value, where + ": cannot resume this run: its '" + name + "' is '" +
                                                stored.at(name) + "', this run's is '" + value + "'");
  }
  const ModelInfo restored = info_from_fields(stored, where);
  try {
    torch::serialize::InputArchive model_archive, optimizer_archive;
    archive.read("model", model_archive);
    require_input(
        archive.try_read("optimizer", optimizer_archive),
        where + ": holds no optimiser state (a model saved for inference): a run cannot resume from it");
    model_->load(model_archive);
    optimizer_->load(optimizer_archive);
  } catch (const c10::Error& error) {
    throw InputError(where + ": its weights or optimiser state do not load (" +
                     std::string(error.what_without_backtrace()) + ")");
  }
  step_ = restored.step;
}

LoadedModel load_model(const std::filesystem::path& path) {
  const std::string where = "model file " + path.string();
  torch::serialize::InputArchive archive = open_archive(path);
  LoadedModel loaded;
  loaded.info = info_from_fields(read_fields(archive, where), where);
  loaded.model = DroNet(loaded.info.config);
  try {
    torch::serialize::InputArchive model_archive;
    archive.read("model", model_archive);
    loaded.model->load(model_archive);
  } catch (const c10::Error& error) {
    throw InputError(where + ": its weights do not load (" + std::string(error.what_without_backtrace()) +
                     ")");
  }
  loaded.model->eval();
  return loaded;
}

}  // namespace dexsynth::learning
