// Static shapes and the arithmetic on them, overflow-checked because shapes come from files.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "omni/dtype.h"

namespace omni::graph {

using Shape = std::vector<int64_t>;

// Largest element count we accept for one tensor (2^40): keeps byte sizes far from overflow.
inline constexpr int64_t kMaxElements = int64_t{1} << 40;

// Product of the dims; throws omni::Error for a negative dim or a count above kMaxElements.
int64_t numel(const Shape& shape);

// numel(shape) * dtype_size(dtype), with the same checks.
size_t byte_size(const Shape& shape, DType dtype);

// "[1, 3, 224, 224]"
std::string to_string(const Shape& shape);

// Maps axis in [-rank, rank) to [0, rank); throws omni::Error naming `what` otherwise.
int64_t normalize_axis(int64_t axis, int64_t rank, const std::string& what);

// Row-major strides of `shape`, in elements.
std::vector<int64_t> strides_of(const Shape& shape);

// The numpy broadcast of two shapes; throws omni::Error if they do not broadcast.
Shape broadcast_shapes(const Shape& a, const Shape& b);

}  // namespace omni::graph
