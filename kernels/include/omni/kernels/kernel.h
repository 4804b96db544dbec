// A kernel is a small struct of two functions over plain data (TFLite's registration style):
//   prepare(PrepareContext) -- once, at load: read attributes, check dtypes, precompute,
//                              prepack constant weights, say how much scratch run() needs;
//   run(RunContext)         -- every run: compute, with no heap allocation.
// Kernels register themselves with OMNI_REGISTER_KERNEL from their own .cpp file.
//
// Most kernels are stateless at run time: run() only reads its KernelState. A stateful
// kernel (DABN: per-session running statistics, the affine of a task embedding) also sets
// Kernel::control. Then run() may change its state through RunContext::mutable_state, and
// the Session sends it ControlCommands between runs (never during one).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <variant>
#include <vector>

#include "omni/graph/graph.h"
#include "omni/kernels/cpu_features.h"
#include "omni/kernels/precision.h"
#include "omni/kernels/tensor_ref.h"

namespace omni::kernels {

// Per-node state made by prepare(); kernels derive from it for what they precompute.
struct KernelState {
  virtual ~KernelState() = default;
  size_t scratch_bytes = 0;  // arena bytes run() may use as RunContext::scratch
  // Bit i: input i is a constant that prepare() packed into this state, so run() never reads
  // it. A Session then need not bind it: a constant stored as bfloat16 that every reader
  // packed is never widened to float32 (graph::TensorData::stored_as_bf16).
  uint64_t packed_constant_inputs = 0;
  void set_packed(size_t input) { packed_constant_inputs |= uint64_t{1} << input; }
  bool packed(size_t input) const { return input < 64 && (packed_constant_inputs >> input & 1) != 0; }
};

class PrepareContext {
 public:
  // isa: what the session's kernels may use (cpu_features.h); by default the process-wide one.
  // precision: the arithmetic of the GEMM-based kernels (precision.h).
  PrepareContext(const graph::Graph& graph, const graph::Node& node, Isa isa = active_isa(),
                 Precision precision = Precision::kFloat32)
      : graph_(graph), node_(node), isa_(isa), precision_(precision) {}

  const graph::Node& node() const { return node_; }
  const graph::Graph& graph() const { return graph_; }
  Isa isa() const { return isa_; }
  Precision precision() const { return precision_; }
  size_t num_inputs() const { return node_.inputs.size(); }
  size_t num_outputs() const { return node_.outputs.size(); }
  bool has_input(size_t i) const { return node_.has_input(i); }
  const graph::Value& input(size_t i) const { return graph_.value(node_.inputs.at(i)); }
  const graph::Value& output(size_t i) const { return graph_.value(node_.outputs.at(i)); }
  // Throws omni::Error "<node label>: <message>" unless `condition` holds.
  void require(bool condition, const std::string& message) const;

 private:
  const graph::Graph& graph_;
  const graph::Node& node_;
  Isa isa_;
  Precision precision_;
};

struct RunContext {
  std::span<const TensorRef> inputs;  // an omitted optional input has data == nullptr
  std::span<const TensorRef> outputs;
  const KernelState* state = nullptr;
  void* scratch = nullptr;  // state->scratch_bytes bytes, 64-byte aligned
  int threads = 1;
  // The same state, writable: set only for kernels with a `control` (stateful ones), null
  // for every other kernel.
  KernelState* mutable_state = nullptr;

  template <typename S> const S& state_as() const { return static_cast<const S&>(*state); }
  template <typename S> S& mutable_state_as() const { return static_cast<S&>(*mutable_state); }
};

// What the Session asks of a stateful kernel between runs. A kernel ignores the commands it
// has no use for; it may throw omni::Error for a bad argument (before changing anything).
// SetTaskEmbedding: route this task embedding to the kernel's affine parameters (done here,
//   once, never per run); an empty span goes back to the per-task tables.
struct SetTaskEmbedding {
  std::span<const float> embedding;
};
// SetAdaptation: adapt = true updates running statistics in every run; false freezes them.
struct SetAdaptation {
  bool adapt = false;
};
// ResetState: back to the statistics of the model file.
struct ResetState {};
// SaveState: appends the mutable state (as floats) to *out; LoadState takes exactly what
// SaveState appended (the Session checks the size).
struct SaveState {
  std::vector<float>* out = nullptr;
};
struct LoadState {
  std::span<const float> in;
};
using ControlCommand = std::variant<SetTaskEmbedding, SetAdaptation, ResetState, SaveState, LoadState>;

using PrepareFn = std::unique_ptr<KernelState> (*)(const PrepareContext&);
using RunFn = void (*)(const RunContext&);
// Whether a kernel takes this node (dtype, attributes, CPU features); null: takes every node.
using SupportsFn = bool (*)(const PrepareContext&);
using ControlFn = void (*)(KernelState& state, const ControlCommand& command);

struct Kernel {
  std::string_view op;    // the op type it implements
  std::string_view name;  // e.g. "ref", "conv_f32_winograd_avx512": shown in reports
  int priority = 0;       // the registry picks the supported kernel of highest priority
  PrepareFn prepare = nullptr;
  RunFn run = nullptr;
  SupportsFn supports = nullptr;
  ControlFn control = nullptr;  // set: the kernel is stateful (see the top of this file)
  // Output 0 is input 0's bytes as they are (Reshape and kin): a Session makes the output a
  // view of the input's buffer and never calls run(), which copies (for callers without a
  // planner, and for kernel tests).
  bool output_is_input0 = false;
};

// The reference kernels' priority: every optimized kernel outranks it.
inline constexpr int kReferencePriority = 0;

// Default prepare for kernels that need no state.
std::unique_ptr<KernelState> prepare_stateless(const PrepareContext&);

}  // namespace omni::kernels
