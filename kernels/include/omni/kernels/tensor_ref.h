// A kernel's view of one tensor: dtype, shape and a pointer into the arena (or into a
// constant). Built once at load; run() only reads it.
#pragma once

#include <cstdint>

#include "omni/dtype.h"
#include "omni/graph/shape.h"

namespace omni::kernels {

struct TensorRef {
  DType dtype = DType::kFloat32;
  graph::Shape shape;
  void* data = nullptr;
  int64_t numel = 0;

  template <typename T> T* as() const { return static_cast<T*>(data); }
  size_t bytes() const { return static_cast<size_t>(numel) * dtype_size(dtype); }
  int64_t rank() const { return static_cast<int64_t>(shape.size()); }
  int64_t dim(int64_t i) const { return shape[static_cast<size_t>(i)]; }
};

}  // namespace omni::kernels
