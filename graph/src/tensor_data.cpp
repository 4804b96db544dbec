#include "omni/graph/tensor_data.h"

#include <cstdlib>
#include <new>

namespace omni::graph {

TensorData TensorData::copy_bytes(const std::byte* data, size_t size) {
  constexpr size_t kAlign = 64;
  const size_t padded = (size + kAlign - 1) / kAlign * kAlign;
  void* buffer = std::aligned_alloc(kAlign, padded == 0 ? kAlign : padded);
  if (!buffer) throw std::bad_alloc();
  if (size) std::memcpy(buffer, data, size);
  std::shared_ptr<const void> owner(buffer, [](const void* p) { std::free(const_cast<void*>(p)); });
  return TensorData(std::move(owner), static_cast<const std::byte*>(buffer), size);
}

}  // namespace omni::graph
