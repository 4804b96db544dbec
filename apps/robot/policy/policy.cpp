#include "policy/policy.h"

#include <filesystem>
#include <variant>

#include "core/config_path.h"
#include "omni/omni.h"

namespace omni::robot {

namespace {

// Typed metadata with errors that say which key of which model file is wrong.
class MetadataReader {
 public:
  MetadataReader(const graph::Metadata& metadata, std::string model) : metadata_(metadata), model_(std::move(model)) {}

  const graph::MetaValue& get(const std::string& key) const {
    auto it = metadata_.find(key);
    if (it == metadata_.end()) {
      throw Error(model_ + ": the model's metadata has no '" + key +
                  "' (export it with converters/torch: python3 -m omniadapt.export, then omni-convert)");
    }
    return it->second;
  }
  bool has(const std::string& key) const { return metadata_.contains(key); }

  int integer(const std::string& key, int lo, int hi) const {
    const auto* v = std::get_if<int64_t>(&get(key));
    if (!v) fail(key, "is not an integer");
    if (*v < lo || *v > hi) fail(key, "is " + std::to_string(*v) + ", expected " + std::to_string(lo) + ".." + std::to_string(hi));
    return static_cast<int>(*v);
  }
  std::vector<int64_t> integers(const std::string& key) const {
    const auto* v = std::get_if<std::vector<int64_t>>(&get(key));
    if (!v) fail(key, "is not a list of integers");
    return *v;
  }
  std::vector<std::string> strings(const std::string& key) const {
    const auto* v = std::get_if<std::vector<std::string>>(&get(key));
    if (!v) fail(key, "is not a list of strings");
    return *v;
  }

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw Error(model_ + ": metadata '" + key + "' " + problem);
  }

 private:
  const graph::Metadata& metadata_;
  std::string model_;
};

// The element count a shape promises, or throws.
void expect_shape(const TensorView& view, const std::vector<int64_t>& shape, const std::string& model) {
  const auto actual = view.shape();
  bool same = actual.size() == shape.size();
  for (std::size_t i = 0; same && i < shape.size(); ++i) same = actual[i] == shape[i];
  if (!same) {
    auto text = [](auto dims) {
      std::string s = "[";
      for (std::size_t i = 0; i < dims.size(); ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
      return s + "]";
    };
    throw Error(model + ": " + std::string(view.name()) + " is " + text(actual) + ", the metadata says " + text(shape));
  }
}

}  // namespace

struct Policy::Impl {
  Session session;
  PolicyInfo info;
  std::span<std::uint8_t> images;
  std::span<float> state;
  std::span<const float> actions;
  std::span<const float> attention;
};

Policy::Policy(const Params& policy, const std::string& config_dir) {
  const std::string model = resolve_config_path(config_dir, policy.string("model"));
  const std::string task = policy.string("task", "");
  const std::string dabn = policy.choice("dabn", {"freeze", "adapt"}, "freeze");
  const std::int64_t threads = policy.integer("threads", 1);
  if (threads < 1 || threads > 256) policy.fail("threads", "must be from 1 to 256");
  policy.reject_unknown();

  if (!std::filesystem::exists(model)) policy.fail("model", "no such file: " + model);
  SessionOptions options;
  options.threads = static_cast<int>(threads);
  Session session = Session::load(model, options);

  const MetadataReader meta(session.metadata(), model);
  PolicyInfo info;
  info.camera_names = meta.strings("camera_names");
  if (info.camera_names.empty()) meta.fail("camera_names", "is empty");
  const std::vector<int64_t> size = meta.integers("image_size");
  if (size.size() != 2 || size[0] < 1 || size[1] < 1 || size[0] > 4096 || size[1] > 4096) {
    meta.fail("image_size", "must be [H, W] with 1 <= H, W <= 4096");
  }
  info.image_height = static_cast<int>(size[0]);
  info.image_width = static_cast<int>(size[1]);
  info.state_dim = meta.integer("state_dim", 1, 1024);
  info.action_dim = meta.integer("action_dim", 1, 1024);
  info.chunk_size = meta.integer("chunk_size", 1, 10000);
  info.task_names = meta.has("task_names") ? meta.strings("task_names") : std::vector<std::string>{};

  const auto n = static_cast<int64_t>(info.camera_names.size());
  const TensorView images = session.input("images");
  expect_shape(images, {1, n, 3, info.image_height, info.image_width}, model);
  const TensorView qpos = session.input("qpos");
  expect_shape(qpos, {1, info.state_dim}, model);
  if (!task.empty()) {
    try {
      session.set_task(task);
    } catch (const Error& e) {
      policy.fail("task", e.what());
    }
  } else if (!info.task_names.empty()) {
    session.set_task(info.task_names.front());
  }
  // Warm-up before adapt mode is on (so it moves no statistics): the first run may
  // allocate, later ones do not.
  session.run();
  const TensorView actions = session.output("actions");
  expect_shape(actions, {1, info.chunk_size, info.action_dim}, model);

  impl_ = std::make_unique<Impl>(Impl{std::move(session), std::move(info), {}, {}, {}, {}});
  Impl& p = *impl_;
  p.images = p.session.input("images").values<std::uint8_t>();
  p.state = p.session.input("qpos").values<float>();
  p.actions = p.session.output("actions").values<const float>();
  for (std::size_t i = 0; i < p.session.num_outputs(); ++i) {
    const TensorView out = p.session.output(i);
    if (out.name() != "spatial_attention") continue;
    const auto shape = out.shape();
    if (shape.size() != 4 || shape[0] != 1 || shape[1] != n) {
      throw Error(model + ": spatial_attention must be [1, " + std::to_string(n) + ", h, w]");
    }
    p.info.attention_height = static_cast<int>(shape[2]);
    p.info.attention_width = static_cast<int>(shape[3]);
    p.attention = out.values<const float>();
  }

  if (dabn == "adapt") {
    try {
      p.session.set_dabn_mode(DabnMode::kAdapt);
    } catch (const Error& e) {
      policy.fail("dabn", e.what());
    }
  }
}

Policy::~Policy() = default;
Policy::Policy(Policy&&) noexcept = default;
Policy& Policy::operator=(Policy&&) noexcept = default;

const PolicyInfo& Policy::info() const { return impl_->info; }
void Policy::set_task(const std::string& task) { impl_->session.set_task(task); }
std::span<std::uint8_t> Policy::images() { return impl_->images; }
std::span<float> Policy::state() { return impl_->state; }
void Policy::run() { impl_->session.run(); }
void Policy::reset() { impl_->session.reset_dabn(); }
std::span<const float> Policy::actions() const { return impl_->actions; }
std::span<const float> Policy::spatial_attention() const { return impl_->attention; }

}  // namespace omni::robot
