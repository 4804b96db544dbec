// OminiAdapt runtime: load a model file once, then run it at a fixed rate.
//
//   #include "omni/omni.h"
//
//   omni::SessionOptions options;
//   options.threads = 2;                                   // threads for run() (kernels/parallel_for.h)
//   omni::Session session = omni::Session::load("policy.omni", options);
//   //   load = mmap + verify the file, infer shapes, pick a kernel per node,
//   //   prepack weights, plan one arena. Everything expensive happens here, once.
//
//   session.set_task("pick");                             // a name from metadata "task_names"
//   session.set_dabn_mode(omni::DabnMode::kAdapt);        // optional: online adaptation
//
//   omni::TensorView images = session.input("images");    // lives in the arena
//   std::span<uint8_t> pixels = images.values<uint8_t>(); // write your frame here
//   fill_from_camera(pixels);
//
//   session.run();                                        // no heap allocation after the first
//
//   omni::TensorView actions = session.output("actions"); // also in the arena
//   for (float a : actions.values<float>()) send(a);      // valid until the next run()
//
//   std::printf("arena: %zu bytes\n", session.arena_bytes());
//
// Tasks (OmniAdapt's DABN layers, converters/torch/README.md): set_task() switches between
// the trained tasks between runs, without copying any weight; set_task_embedding() routes an
// unseen 64-d embedding through each DABN's MLP once. In adapt mode each run() normalizes
// with its own frame's statistics and moves the current task's running statistics towards
// them (frozen runs later use those); reset_dabn() returns to the trained statistics,
// snapshot_dabn()/restore_dabn() save and bring back an adapted state.
//
// Errors (a malformed file, an unknown input or task name, a dtype mismatch) throw
// omni::Error with a message naming the problem. run() itself does not throw for a loaded
// session. A Session is movable, not copyable; use one Session per thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "omni/dtype.h"
#include "omni/error.h"
#include "omni/graph/metadata.h"
#include "omni/kernels/cpu_features.h"
#include "omni/kernels/precision.h"

namespace omni {

namespace graph {
class Graph;
}

// A typed window onto one input or output tensor inside a session's arena (or onto a
// constant, for an output that is one). Cheap to copy; valid while its Session lives.
class TensorView {
 public:
  TensorView(std::string_view name, DType dtype, std::span<const int64_t> shape, void* data, size_t numel)
      : name_(name), dtype_(dtype), shape_(shape), data_(data), numel_(numel) {}

  std::string_view name() const { return name_; }
  DType dtype() const { return dtype_; }
  std::span<const int64_t> shape() const { return shape_; }
  size_t numel() const { return numel_; }
  size_t bytes() const { return numel_ * dtype_size(dtype_); }
  void* data() const { return data_; }

  // The elements as T; throws omni::Error if T is not the tensor's dtype.
  template <typename T>
  std::span<T> values() const {
    check(dtype_of<std::remove_const_t<T>>() == dtype_,
          "tensor '" + std::string(name_) + "' is " + std::string(dtype_name(dtype_)) + ", not " +
              std::string(dtype_name(dtype_of<std::remove_const_t<T>>())));
    return {static_cast<T*>(data_), numel_};
  }

 private:
  std::string_view name_;
  DType dtype_;
  std::span<const int64_t> shape_;
  void* data_;
  size_t numel_;
};

enum class KernelChoice {
  kFastest,    // the best kernel each node supports on this CPU
  kReference,  // the plain reference kernels only (the oracle; slow)
};

// What DABN layers do with their statistics in run().
enum class DabnMode {
  kFreeze,  // normalize with the task's running statistics (the default)
  kAdapt,   // normalize with the run's batch statistics (all views and pixels), then move
            // the task's running statistics towards them (PyTorch's momentum rule)
};

// The running statistics of every task of every DABN layer of a session (see
// Session::snapshot_dabn). Restorable into any session of the same model.
class DabnSnapshot {
 public:
  bool empty() const { return values_.empty(); }
  // Per DABN layer in run order: running_mean [num_tasks, C], then running_var [num_tasks, C].
  std::span<const float> values() const& { return values_; }
  std::span<const float> values() const&& = delete;  // would dangle: keep the snapshot

 private:
  friend class Session;
  std::vector<size_t> layout_;  // values per DABN layer, in step order
  std::vector<float> values_;
};

struct SessionOptions {
  int threads = 1;
  KernelChoice kernels = KernelChoice::kFastest;
  // The largest arena (activations and scratch) a model may ask for; a model file declaring
  // more (a hostile one can declare terabytes in a few bytes) is refused at load with the
  // size it needs. 0: half of this machine's physical memory.
  size_t max_arena_bytes = 0;
  // The best instruction set the optimized kernels may use: the session takes the best the
  // CPU has that is neither above this nor above the process-wide cap (the environment
  // variable OMNI_ISA, kernels::set_isa_cap). kReference gives the plain reference kernels'
  // code paths wherever an optimized kernel would be ISA-specific.
  kernels::Isa max_isa = kernels::Isa::kAvx512;
  // The arithmetic of Gemm, MatMul and the GEMM convolutions (im2col, 1x1;
  // omni/kernels/precision.h): kBf16 rounds their operands to bfloat16 and sums in float32;
  // every other op (Winograd convolutions and those of fewer than 64 filters included) stays
  // float32. Unset: each layer at the precision the model file gives it (omni-convert
  // --precision; float32 unless chosen lower). Set: every layer at this one.
  std::optional<kernels::Precision> precision;
  // With `precision` set below float32: the output heads (the last layers before a graph
  // output, whose rounding reaches the outputs unaveraged; runtime/src/precision_plan.h) stay
  // float32. false puts them at `precision` too.
  bool float32_heads = true;
};

// Where the time and memory of a loaded session go.
struct StepInfo {
  std::string node;    // "Conv 'conv1'"
  std::string kernel;  // the kernel chosen for it
  size_t node_index = 0;  // the node's index in the session's graph (graph::Graph::nodes)
};

class Session {
 public:
  static Session load(const std::string& model_path, const SessionOptions& options = {});
  // From a graph built in memory (converters, tests); the graph is validated and shape-inferred.
  static Session from_graph(graph::Graph graph, const SessionOptions& options = {});

  Session(Session&&) noexcept;
  Session& operator=(Session&&) noexcept;
  ~Session();

  size_t num_inputs() const;
  size_t num_outputs() const;
  TensorView input(size_t index) const;
  TensorView output(size_t index) const;
  // By name; throws omni::Error naming the known names if there is none such.
  TensorView input(std::string_view name) const;
  TensorView output(std::string_view name) const;

  void run();
  // run(), timing each step: step_seconds[k] = the wall time of steps()[k]. For profiling
  // (omni-run --profile); step_seconds must hold steps().size() values.
  void run_timed(std::span<double> step_seconds);

  // --- Tasks and DABN (between runs; none of these runs the model) -------------------
  // Selects a trained task by name (the model metadata's "task_names"): writes its index
  // into the graph input every DABN reads as its task, and drops any set_task_embedding().
  // Throws omni::Error listing the known names for an unknown one, or if the model has no
  // tasks. (Writing that input directly works too; an index outside [0, num_tasks) makes
  // run() fill each DABN output, and so the actions, with NaN: it never reads out of bounds.)
  void set_task(std::string_view name);
  // Routes an unseen task embedding (embedding_dim values, 64 for OmniAdapt) through every
  // DABN layer's routing MLP, once, here: the following runs use its gamma/beta with the
  // running statistics of the current task (choose that with set_task first). Throws
  // omni::Error for a wrong length or a model without DABN layers.
  void set_task_embedding(std::span<const float> embedding);
  // kFreeze (the default) or kAdapt. Throws omni::Error for a model without DABN layers, or
  // for kAdapt when a DABN layer sees a single value per channel.
  void set_dabn_mode(DabnMode mode);
  DabnMode dabn_mode() const;
  // Every task's running statistics back to the model file's (mode and task stay).
  void reset_dabn();
  // The running statistics of all tasks of all DABN layers (empty for a model without them).
  DabnSnapshot snapshot_dabn() const;
  // Brings a snapshot back; throws omni::Error if it was taken of another model.
  void restore_dabn(const DabnSnapshot& snapshot);

  // Bytes of the one arena holding every activation, input, output and scratch buffer.
  size_t arena_bytes() const;
  // The sum of the sizes of all those buffers, as if none were reused.
  size_t unshared_bytes() const;
  std::vector<StepInfo> steps() const;
  // The model file's typed key/value metadata ("producer", "model_name", ...).
  const graph::Metadata& metadata() const;

 private:
  struct Impl;
  explicit Session(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace omni
