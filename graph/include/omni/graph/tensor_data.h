// Constant tensor bytes with shared ownership. The bytes may live in a heap buffer (built by
// a converter) or inside a memory-mapped model file (the loader); either way the owner is
// kept alive by the shared_ptr, and nothing is copied.
#pragma once

#include <cstddef>
#include <cstring>
#include <memory>
#include <span>
#include <vector>

namespace omni::graph {

class TensorData {
 public:
  TensorData() = default;
  // Aliases `size` bytes at `data`, keeping `owner` alive.
  TensorData(std::shared_ptr<const void> owner, const std::byte* data, size_t size)
      : owner_(std::move(owner)), data_(data), size_(size) {}

  // Takes the bytes of a vector (a copy of `values`' storage, 64-byte aligned).
  template <typename T>
  static TensorData copy_of(std::span<const T> values) {
    return copy_bytes(reinterpret_cast<const std::byte*>(values.data()), values.size_bytes());
  }
  static TensorData copy_bytes(const std::byte* data, size_t size);

  const std::byte* data() const { return data_; }
  size_t size() const { return size_; }
  template <typename T> const T* as() const { return reinterpret_cast<const T*>(data_); }

 private:
  std::shared_ptr<const void> owner_;
  const std::byte* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace omni::graph
