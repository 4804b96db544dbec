// Constant tensor bytes with shared ownership. The bytes may live in a heap buffer (built by
// a converter) or inside a memory-mapped model file (the loader); either way the owner is
// kept alive by the shared_ptr, and nothing is copied.
//
// A float32 constant may be stored as bfloat16 (omni-convert stores so the weights that only
// bf16 kernels read, which round them anyway): then the stored bytes are the top halves of
// the floats. data() still gives the float32 bytes, widened exactly on the first call and kept
// from then on; the bf16 kernels pack from bf16_bytes() instead, so in a session that runs
// them the widened copy is never made.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>
#include <span>
#include <utility>
#include <vector>

namespace omni::graph {

// Where aliased bytes live. In a read-only file mapping (the loader's), pages nothing reads any
// more may be dropped from memory (release_pages): the file gives them back if read again.
enum class Backing { kMemory, kFileMapping };

class TensorData {
 public:
  TensorData() = default;
  // Aliases `size` bytes at `data`, keeping `owner` alive.
  TensorData(std::shared_ptr<const void> owner, const std::byte* data, size_t size, Backing backing = Backing::kMemory)
      : owner_(std::move(owner)), data_(data), size_(size), backing_(backing) {}

  // Takes the bytes of a vector (a copy of `values`' storage, 64-byte aligned).
  template <typename T>
  static TensorData copy_of(std::span<const T> values) {
    return copy_bytes(reinterpret_cast<const std::byte*>(values.data()), values.size_bytes());
  }
  static TensorData copy_bytes(const std::byte* data, size_t size);

  // Float32 values stored as bfloat16: `count` halves at `halves` (2-byte aligned), aliased,
  // keeping `owner` alive; or a copy of `halves`.
  static TensorData bf16_alias(std::shared_ptr<const void> owner, const std::byte* halves, size_t count,
                               Backing backing = Backing::kMemory);
  static TensorData bf16_copy_of(std::span<const uint16_t> halves);

  // The float32 bytes (for a bfloat16-stored constant: widened on the first call).
  const std::byte* data() const { return bf16_ ? bf16_->widened() : data_; }
  size_t size() const { return size_; }
  template <typename T>
  const T* as() const {
    return reinterpret_cast<const T*>(data());
  }

  // Whether the bytes are stored as bfloat16; then bf16_bytes() are the stored bytes (size() / 2
  // of them, the bits of element i at 2 * i, little-endian) and widened() says whether data()
  // has made the float32 copy.
  bool stored_as_bf16() const { return bf16_ != nullptr; }
  std::span<const std::byte> bf16_bytes() const { return {data_, size_ / 2}; }
  bool widened() const { return bf16_ && bf16_->is_widened(); }

  // In a file mapping: drops the whole pages of the stored bytes from this process's memory
  // (madvise MADV_DONTNEED; a later read faults them back in from the file). For bytes a
  // kernel has packed into its own state. Elsewhere: nothing.
  void release_pages() const;
  static void release_file_pages(const std::byte* data, size_t size);  // the same for any range

 private:
  // The float32 copy of a bfloat16-stored constant, made once (thread-safe) and shared by
  // every copy of the TensorData.
  class Widening {
   public:
    Widening(const std::byte* halves, size_t count) : halves_(halves), count_(count) {}
    const std::byte* widened();
    bool is_widened() const { return floats_.load(std::memory_order_acquire) != nullptr; }

   private:
    const std::byte* halves_;
    size_t count_;
    std::once_flag once_;
    std::shared_ptr<const void> owner_;  // of floats_
    std::atomic<const std::byte*> floats_{nullptr};
  };

  static std::pair<std::shared_ptr<const void>, std::byte*> allocate(size_t size);

  std::shared_ptr<const void> owner_;
  const std::byte* data_ = nullptr;  // the stored bytes
  size_t size_ = 0;                  // of the float32 view
  Backing backing_ = Backing::kMemory;
  std::shared_ptr<Widening> bf16_;   // set: stored as bfloat16
};

}  // namespace omni::graph
