// Session: load once (schedule, kernel choice, prepack, memory plan), then run() walks a
// flat list of prepared steps over one arena.
#include <algorithm>
#include <cstdlib>
#include <new>

#include "memory_planner.h"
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
};

struct FreeDeleter {
  void operator()(std::byte* p) const { std::free(p); }
};

}  // namespace

struct Session::Impl {
  graph::Graph graph;  // owns the constants (and, through them, the file mapping)
  std::vector<Step> steps;
  std::unique_ptr<std::byte, FreeDeleter> arena;
  size_t arena_bytes = 0;
  size_t unshared_bytes = 0;
  std::vector<void*> value_data;  // per value: where its bytes are at run time
  int threads = 1;

  void plan(const SessionOptions& options);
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

  // Time t = 0 is the caller writing the inputs; node order[k] runs at t = k + 1; outputs are
  // read at t = order.size() + 1.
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
    for (graph::ValueId id : node.outputs) request(id, k + 1);
  }
  for (graph::ValueId id : graph.outputs) {
    if (request_of[id] != kUnplanned) requests[request_of[id]].last_step = end_time;
  }

  // Choose and prepare kernels; their scratch buffers live for their own step only.
  steps.resize(order.size());
  std::vector<size_t> scratch_request(order.size(), kUnplanned);
  for (size_t k = 0; k < order.size(); ++k) {
    const graph::Node& node = graph.nodes[order[k]];
    kernels::PrepareContext ctx(graph, node);
    auto& registry = kernels::KernelRegistry::global();
    const kernels::Kernel* kernel =
        options.kernels == KernelChoice::kReference ? registry.reference(node.op) : registry.select(ctx);
    check(kernel != nullptr, node.label() + ": no kernel implements this node");
    Step& step = steps[k];
    step.kernel = kernel;
    step.state = kernel->prepare(ctx);
    step.label = node.label();
    if (step.state->scratch_bytes) {
      scratch_request[k] = requests.size();
      requests.push_back({step.state->scratch_bytes, k + 1, k + 1});
    }
  }

  const runtime::MemoryPlan memory = runtime::plan_memory(requests);
  arena_bytes = memory.arena_bytes;
  for (const auto& r : requests) unshared_bytes += r.bytes;
  arena.reset(static_cast<std::byte*>(std::aligned_alloc(64, std::max<size_t>(64, (arena_bytes + 63) / 64 * 64))));
  if (!arena) throw std::bad_alloc();
  std::memset(arena.get(), 0, arena_bytes);

  value_data.assign(graph.values.size(), nullptr);
  for (size_t id = 0; id < graph.values.size(); ++id) {
    const graph::Value& v = graph.values[id];
    if (v.is_constant()) {
      value_data[id] = const_cast<std::byte*>(v.constant->data());  // kernels never write inputs
    } else if (request_of[id] != kUnplanned) {
      value_data[id] = arena.get() + memory.offsets[request_of[id]];
    }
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

void Session::run() {
  std::byte* arena = impl_->arena.get();
  for (const Step& step : impl_->steps) {
    kernels::RunContext ctx{step.inputs, step.outputs, step.state.get(), arena + step.scratch_offset, impl_->threads};
    step.kernel->run(ctx);
  }
}

size_t Session::arena_bytes() const { return impl_->arena_bytes; }
size_t Session::unshared_bytes() const { return impl_->unshared_bytes; }
const graph::Metadata& Session::metadata() const { return impl_->graph.metadata; }

std::vector<StepInfo> Session::steps() const {
  std::vector<StepInfo> out;
  for (const Step& s : impl_->steps) out.push_back({s.label, std::string(s.kernel->name)});
  return out;
}

}  // namespace omni
