// OminiAdapt runtime: load a model file once, then run it at a fixed rate.
//
//   #include "omni/omni.h"
//
//   omni::SessionOptions options;
//   options.threads = 2;                                   // OpenMP threads for run()
//   omni::Session session = omni::Session::load("policy.omni", options);
//   //   load = mmap + verify the file, infer shapes, pick a kernel per node,
//   //   prepack weights, plan one arena. Everything expensive happens here, once.
//
//   omni::TensorView images = session.input("images");    // lives in the arena
//   std::span<float> pixels = images.values<float>();     // write your frame here
//   fill_from_camera(pixels);
//
//   session.run();                                        // no heap allocation after the first
//
//   omni::TensorView actions = session.output("actions"); // also in the arena
//   for (float a : actions.values<float>()) send(a);      // valid until the next run()
//
//   std::printf("arena: %zu bytes\n", session.arena_bytes());
//
// Errors (a malformed file, an unknown input name, a dtype mismatch) throw omni::Error with
// a message naming the problem. run() itself does not throw for a loaded session.
// A Session is movable, not copyable; use one Session per thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "omni/dtype.h"
#include "omni/error.h"
#include "omni/graph/metadata.h"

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

struct SessionOptions {
  int threads = 1;
  KernelChoice kernels = KernelChoice::kFastest;
};

// Where the time and memory of a loaded session go.
struct StepInfo {
  std::string node;    // "Conv 'conv1'"
  std::string kernel;  // the kernel chosen for it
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
