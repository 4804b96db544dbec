// Session: load once (schedule, kernel choice, prepack, memory plan), then run() walks a
// flat list of prepared steps over one arena. Stateful kernels (DABN) get their state
// writable in run() and the Session's task/DABN calls as ControlCommands between runs.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

#include "memory_planner.h"
#include "precision_plan.h"
#include "omni/graph/graph.h"
#include "omni/graph/model_file.h"
#include "omni/kernels/registry.h"
#include "omni/omni.h"

namespace omni {

namespace {

struct Step {
  const kernels::Kernel* kernel = nullptr;
  std::unique_ptr<kernels::KernelState> state;
  std::vector<kernels::TensorRef> inputs;
  std::vector<kernels::TensorRef> outputs;
  size_t scratch_offset = 0;
  std::string label;
  size_t node = 0;    // its index in graph.nodes
  bool view = false;  // output 0 is input 0's buffer (Kernel::output_is_input0): nothing to run
};

// One DABN layer: its step, its number of tasks, how many floats its saved state takes.
struct DabnLayer {
  size_t step = 0;
  int64_t num_tasks = 0;
  size_t state_floats = 0;
};

struct FreeDeleter {
  void operator()(std::byte* p) const { std::free(p); }
};

// Half of the physical memory (4 GiB where the system does not say).
size_t default_arena_limit() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return size_t{4} << 30;
  return static_cast<size_t>(pages) / 2 * static_cast<size_t>(page);
}

std::string mebibytes(size_t bytes) {
  char text[48];
  std::snprintf(text, sizeof text, "%.1f MiB", static_cast<double>(bytes) / (1 << 20));
  return text;
}

}  // namespace

struct Session::Impl {
  graph::Graph graph;  // owns the constants (and, through them, the file mapping)
  std::vector<Step> steps;
  std::unique_ptr<std::byte, FreeDeleter> arena;
  size_t arena_bytes = 0;
  size_t unshared_bytes = 0;
  std::vector<void*> value_data;  // per value: where its bytes are at run time
  int threads = 1;

  std::vector<DabnLayer> dabn;
  // The graph input every DABN layer reads as its task, or kNoValue (none, or not one input).
  graph::ValueId task_input = graph::kNoValue;
  DabnMode dabn_mode = DabnMode::kFreeze;
  std::vector<float> task_embedding;  // the one set_task_embedding() routed; empty: the tables

  void plan(const SessionOptions& options);
  void run_step(const Step& step) const;
  void find_dabn_layers(const std::vector<size_t>& order);
  void require_dabn(const char* call) const {
    check(!dabn.empty(), std::string(call) + ": the model has no DABN layers");
  }
  // Sends `command` to every DABN layer, in step order.
  void control_dabn(const kernels::ControlCommand& command) const {
    for (const DabnLayer& layer : dabn) steps[layer.step].kernel->control(*steps[layer.step].state, command);
  }
  TensorView view(graph::ValueId id) const {
    const graph::Value& v = graph.value(id);
    return TensorView(v.name, v.dtype, v.shape, value_data[id], static_cast<size_t>(graph::numel(v.shape)));
  }
  graph::ValueId find(const std::vector<graph::ValueId>& ids, std::string_view name, const char* what) const;
};

void Session::Impl::plan(const SessionOptions& options) {
  check(options.threads >= 1, "threads must be at least 1, got " + std::to_string(options.threads));
  threads = options.threads;
  const std::vector<size_t> order = graph::topological_order(graph);

  // Choose and prepare kernels.
  steps.resize(order.size());
  const std::vector<kernels::Precision> precisions = node_precisions(graph, options.precision, options.float32_heads);
  for (size_t k = 0; k < order.size(); ++k) {
    const graph::Node& node = graph.nodes[order[k]];
    kernels::PrepareContext ctx(graph, node, kernels::active_isa(options.max_isa), precisions[order[k]]);
    auto& registry = kernels::KernelRegistry::global();
    const kernels::Kernel* kernel =
        options.kernels == KernelChoice::kReference ? registry.reference(node.op) : registry.select(ctx);
    check(kernel != nullptr, node.label() + ": no kernel implements this node");
    Step& step = steps[k];
    step.kernel = kernel;
    step.state = kernel->prepare(ctx);
    // What the kernel packed it never reads again: in a mapped model file those pages go (the
    // file gives them back to any later reader), so a session holds its weights once.
    for (size_t i = 0; i < node.inputs.size(); ++i) {
      if (step.state->packed(i)) graph.value(node.inputs[i]).constant->release_pages();
    }
    step.label = node.label();
    step.node = order[k];
    // Graph outputs keep buffers of their own: the caller may write the next inputs, or
    // write into an output, while still reading the others.
    const bool is_graph_output =
        node.outputs.empty() ||
        std::find(graph.outputs.begin(), graph.outputs.end(), node.outputs[0]) != graph.outputs.end();
    step.view = kernel->output_is_input0 && node.has_input(0) && !is_graph_output &&
                graph.value(node.inputs[0]).dtype == graph.value(node.outputs[0]).dtype &&
                graph::numel(graph.value(node.inputs[0]).shape) == graph::numel(graph.value(node.outputs[0]).shape);
  }

  // Buffers. Time t = 0 is the caller writing the inputs; node order[k] runs at t = k + 1;
  // outputs are read at t = order.size() + 1. A view step's output is its input's buffer
  // (then that buffer lives as long as either is read).
  const size_t end_time = order.size() + 1;
  constexpr size_t kUnplanned = static_cast<size_t>(-1);
  std::vector<size_t> request_of(graph.values.size(), kUnplanned);
  std::vector<runtime::BufferRequest> requests;
  auto request = [&](graph::ValueId id, size_t t) {
    request_of[id] = requests.size();
    requests.push_back({graph::byte_size(graph.value(id).shape, graph.value(id).dtype), t, t});
  };
  // Inputs stay untouched by run(): the caller may write them once and run many times.
  for (graph::ValueId id : graph.inputs) {
    request(id, 0);
    requests.back().last_step = end_time;
  }
  for (size_t k = 0; k < order.size(); ++k) {
    const graph::Node& node = graph.nodes[order[k]];
    for (graph::ValueId id : node.inputs) {
      if (id == graph::kNoValue || request_of[id] == kUnplanned) continue;
      size_t& last = requests[request_of[id]].last_step;
      last = std::max(last, k + 1);
    }
    for (graph::ValueId id : node.outputs) {
      if (steps[k].view && id == node.outputs[0]) {
        request_of[id] = request_of[node.inputs[0]];  // kUnplanned for a view of a constant
      } else {
        request(id, k + 1);
      }
    }
  }
  for (graph::ValueId id : graph.outputs) {
    if (request_of[id] != kUnplanned) requests[request_of[id]].last_step = end_time;
  }
  // Scratch buffers live for their own step only.
  std::vector<size_t> scratch_request(order.size(), kUnplanned);
  for (size_t k = 0; k < order.size(); ++k) {
    if (steps[k].state->scratch_bytes && !steps[k].view) {
      scratch_request[k] = requests.size();
      requests.push_back({steps[k].state->scratch_bytes, k + 1, k + 1});
    }
  }

  const size_t arena_limit = options.max_arena_bytes ? options.max_arena_bytes : default_arena_limit();
  const auto check_arena = [&](size_t bytes) {
    check(bytes <= arena_limit, "the model needs an arena of " + mebibytes(bytes) + ", above the limit of " +
                                    mebibytes(arena_limit) +
                                    " (SessionOptions::max_arena_bytes; default half the physical memory)");
  };
  for (const auto& r : requests) check_arena(r.bytes);  // each first: their sum cannot overflow
  const runtime::MemoryPlan memory = runtime::plan_memory(requests);
  check_arena(memory.arena_bytes);
  arena_bytes = memory.arena_bytes;
  for (const auto& r : requests) unshared_bytes += r.bytes;
  arena.reset(static_cast<std::byte*>(std::aligned_alloc(64, std::max<size_t>(64, (arena_bytes + 63) / 64 * 64))));
  if (!arena) throw std::bad_alloc();
  std::memset(arena.get(), 0, arena_bytes);

  // A constant that every step reading it packed at prepare (KernelState::packed) is left
  // unbound: one stored as bfloat16 is then never widened to float32.
  std::vector<bool> read_at_run(graph.values.size(), false);
  for (graph::ValueId id : graph.outputs) read_at_run[id] = true;
  for (size_t k = 0; k < order.size(); ++k) {
    const graph::Node& node = graph.nodes[order[k]];
    for (size_t i = 0; i < node.inputs.size(); ++i) {
      if (node.has_input(i) && !steps[k].state->packed(i)) read_at_run[node.inputs[i]] = true;
    }
  }
  value_data.assign(graph.values.size(), nullptr);
  for (size_t id = 0; id < graph.values.size(); ++id) {
    const graph::Value& v = graph.values[id];
    if (v.is_constant()) {
      if (read_at_run[id]) value_data[id] = const_cast<std::byte*>(v.constant->data());  // kernels never write inputs
    } else if (request_of[id] != kUnplanned) {
      value_data[id] = arena.get() + memory.offsets[request_of[id]];
    }
  }
  for (size_t k = 0; k < order.size(); ++k) {  // in run order, so views of views resolve
    const graph::Node& node = graph.nodes[order[k]];
    if (steps[k].view) value_data[node.outputs[0]] = value_data[node.inputs[0]];
  }
  auto ref = [&](graph::ValueId id) {
    kernels::TensorRef r;
    if (id == graph::kNoValue) return r;
    const graph::Value& v = graph.value(id);
    r.dtype = v.dtype;
    r.shape = v.shape;
    r.data = value_data[id];
    r.numel = graph::numel(v.shape);
    return r;
  };
  for (size_t k = 0; k < order.size(); ++k) {
    const graph::Node& node = graph.nodes[order[k]];
    Step& step = steps[k];
    for (graph::ValueId id : node.inputs) step.inputs.push_back(ref(id));
    for (graph::ValueId id : node.outputs) step.outputs.push_back(ref(id));
    if (scratch_request[k] != kUnplanned) step.scratch_offset = memory.offsets[scratch_request[k]];
  }
  find_dabn_layers(order);
}

void Session::Impl::find_dabn_layers(const std::vector<size_t>& order) {
  bool one_task_input = true;
  for (size_t k = 0; k < order.size(); ++k) {
    const graph::Node& node = graph.nodes[order[k]];
    if (node.op != "DABN") continue;
    const Step& step = steps[k];
    check(step.kernel->control != nullptr, step.label + ": its kernel '" + std::string(step.kernel->name) +
                                               "' has no control function, which a DABN kernel needs");
    std::vector<float> saved;
    step.kernel->control(*step.state, kernels::SaveState{&saved});
    dabn.push_back({k, node.attr_int("num_tasks", 0), saved.size()});
    const graph::ValueId task = node.inputs[1];
    if (dabn.size() == 1) task_input = task;
    one_task_input = one_task_input && task == task_input;
  }
  const bool is_graph_input =
      std::find(graph.inputs.begin(), graph.inputs.end(), task_input) != graph.inputs.end();
  if (!one_task_input || !is_graph_input) task_input = graph::kNoValue;
}

graph::ValueId Session::Impl::find(const std::vector<graph::ValueId>& ids, std::string_view name, const char* what) const {
  std::string known;
  for (graph::ValueId id : ids) {
    if (graph.value(id).name == name) return id;
    known += (known.empty() ? "" : ", ") + graph.value(id).name;
  }
  throw Error("the model has no " + std::string(what) + " named '" + std::string(name) + "' (it has: " + known + ")");
}

Session::Session(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Session::Session(Session&&) noexcept = default;
Session& Session::operator=(Session&&) noexcept = default;
Session::~Session() = default;

Session Session::from_graph(graph::Graph graph, const SessionOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->graph = std::move(graph);
  graph::infer_shapes(impl->graph);
  impl->plan(options);
  return Session(std::move(impl));
}

Session Session::load(const std::string& model_path, const SessionOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->graph = graph::read_model_file(model_path);  // verified and shape-checked
  impl->plan(options);
  return Session(std::move(impl));
}

size_t Session::num_inputs() const { return impl_->graph.inputs.size(); }
size_t Session::num_outputs() const { return impl_->graph.outputs.size(); }

TensorView Session::input(size_t index) const {
  check(index < num_inputs(), "input index " + std::to_string(index) + " is out of range");
  return impl_->view(impl_->graph.inputs[index]);
}
TensorView Session::output(size_t index) const {
  check(index < num_outputs(), "output index " + std::to_string(index) + " is out of range");
  return impl_->view(impl_->graph.outputs[index]);
}
TensorView Session::input(std::string_view name) const { return impl_->view(impl_->find(impl_->graph.inputs, name, "input")); }
TensorView Session::output(std::string_view name) const {
  return impl_->view(impl_->find(impl_->graph.outputs, name, "output"));
}

void Session::Impl::run_step(const Step& step) const {
  kernels::KernelState* mutable_state = step.kernel->control ? step.state.get() : nullptr;
  kernels::RunContext ctx{step.inputs, step.outputs, step.state.get(), arena.get() + step.scratch_offset, threads,
                          mutable_state};
  step.kernel->run(ctx);
}

void Session::run() {
  for (const Step& step : impl_->steps) {
    if (!step.view) impl_->run_step(step);
  }
}

void Session::run_timed(std::span<double> step_seconds) {
  check(step_seconds.size() == impl_->steps.size(), "run_timed: step_seconds holds " +
                                                        std::to_string(step_seconds.size()) + " values, the session has " +
                                                        std::to_string(impl_->steps.size()) + " steps");
  using clock = std::chrono::steady_clock;
  for (size_t k = 0; k < impl_->steps.size(); ++k) {
    const clock::time_point t0 = clock::now();
    if (!impl_->steps[k].view) impl_->run_step(impl_->steps[k]);
    step_seconds[k] = std::chrono::duration<double>(clock::now() - t0).count();
  }
}

void Session::set_task(std::string_view name) {
  Impl& m = *impl_;
  m.require_dabn("set_task");
  const auto it = m.graph.metadata.find("task_names");
  const auto* names = it == m.graph.metadata.end() ? nullptr : std::get_if<std::vector<std::string>>(&it->second);
  check(names && !names->empty(), "set_task: the model's metadata has no task_names list");
  std::string known;
  for (const std::string& n : *names) known += (known.empty() ? "'" : ", '") + n + "'";
  const auto found = std::find(names->begin(), names->end(), name);
  check(found != names->end(), "set_task: the model has no task named '" + std::string(name) + "' (its tasks: " + known + ")");
  check(m.task_input != graph::kNoValue, "set_task: the model's DABN layers do not read their task from one graph input");
  const TensorView task = m.view(m.task_input);
  check(task.dtype() == DType::kInt64 && task.numel() == 1,
        "set_task: the task input '" + std::string(task.name()) + "' is not one int64");
  const int64_t index = found - names->begin();
  for (const DabnLayer& layer : m.dabn) {
    check(index < layer.num_tasks, "set_task: task '" + std::string(name) + "' is number " + std::to_string(index) +
                                       ", but " + m.steps[layer.step].label + " has " +
                                       std::to_string(layer.num_tasks) + " tasks");
  }
  task.values<int64_t>()[0] = index;
  m.control_dabn(kernels::SetTaskEmbedding{});
  m.task_embedding.clear();
}

void Session::set_task_embedding(std::span<const float> embedding) {
  Impl& m = *impl_;
  m.require_dabn("set_task_embedding");
  check(!embedding.empty(), "set_task_embedding: the embedding is empty");
  try {
    m.control_dabn(kernels::SetTaskEmbedding{embedding});
  } catch (const Error& e) {
    m.control_dabn(kernels::SetTaskEmbedding{m.task_embedding});  // every layer as it was
    throw Error(std::string("set_task_embedding: ") + e.what());
  }
  m.task_embedding.assign(embedding.begin(), embedding.end());
}

void Session::set_dabn_mode(DabnMode mode) {
  Impl& m = *impl_;
  m.require_dabn("set_dabn_mode");
  try {
    m.control_dabn(kernels::SetAdaptation{mode == DabnMode::kAdapt});
  } catch (const Error& e) {
    m.control_dabn(kernels::SetAdaptation{m.dabn_mode == DabnMode::kAdapt});
    throw Error(std::string("set_dabn_mode: ") + e.what());
  }
  m.dabn_mode = mode;
}

DabnMode Session::dabn_mode() const { return impl_->dabn_mode; }

void Session::reset_dabn() { impl_->control_dabn(kernels::ResetState{}); }

DabnSnapshot Session::snapshot_dabn() const {
  DabnSnapshot snapshot;
  for (const DabnLayer& layer : impl_->dabn) snapshot.layout_.push_back(layer.state_floats);
  impl_->control_dabn(kernels::SaveState{&snapshot.values_});
  return snapshot;
}

void Session::restore_dabn(const DabnSnapshot& snapshot) {
  const Impl& m = *impl_;
  bool same_layout = snapshot.layout_.size() == m.dabn.size();
  size_t total = 0;
  for (size_t i = 0; same_layout && i < m.dabn.size(); ++i) {
    same_layout = snapshot.layout_[i] == m.dabn[i].state_floats;
    total += m.dabn[i].state_floats;
  }
  check(same_layout && total == snapshot.values_.size(),
        "restore_dabn: the snapshot (" + std::to_string(snapshot.layout_.size()) +
            " DABN layers) does not fit this model's " + std::to_string(m.dabn.size()) +
            " DABN layers: it was taken of another model");
  size_t offset = 0;
  for (const DabnLayer& layer : m.dabn) {
    const Step& step = m.steps[layer.step];
    step.kernel->control(*step.state, kernels::LoadState{std::span(snapshot.values_).subspan(offset, layer.state_floats)});
    offset += layer.state_floats;
  }
}

size_t Session::arena_bytes() const { return impl_->arena_bytes; }
size_t Session::unshared_bytes() const { return impl_->unshared_bytes; }
const graph::Metadata& Session::metadata() const { return impl_->graph.metadata; }

std::vector<StepInfo> Session::steps() const {
  std::vector<StepInfo> out;
  for (const Step& s : impl_->steps) {
    out.push_back({s.label, std::string(s.kernel->name) + (s.view ? " (a view of its input: no copy)" : ""), s.node});
  }
  return out;
}

}  // namespace omni
