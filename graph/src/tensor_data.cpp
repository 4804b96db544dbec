#include "omni/graph/tensor_data.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <new>

namespace omni::graph {

std::pair<std::shared_ptr<const void>, std::byte*> TensorData::allocate(size_t size) {
  constexpr size_t kAlign = 64;
  const size_t padded = (size + kAlign - 1) / kAlign * kAlign;
  void* buffer = std::aligned_alloc(kAlign, padded == 0 ? kAlign : padded);
  if (!buffer) throw std::bad_alloc();
  std::shared_ptr<const void> owner(buffer, [](const void* p) { std::free(const_cast<void*>(p)); });
  return {std::move(owner), static_cast<std::byte*>(buffer)};
}

TensorData TensorData::copy_bytes(const std::byte* data, size_t size) {
  auto [owner, bytes] = allocate(size);
  if (size) std::memcpy(bytes, data, size);
  return TensorData(std::move(owner), bytes, size);
}

TensorData TensorData::bf16_alias(std::shared_ptr<const void> owner, const std::byte* halves, size_t count,
                                  Backing backing) {
  TensorData t(std::move(owner), halves, count * sizeof(float), backing);
  t.bf16_ = std::make_shared<Widening>(halves, count);
  return t;
}

TensorData TensorData::bf16_copy_of(std::span<const uint16_t> halves) {
  TensorData copy = copy_of(halves);
  return bf16_alias(copy.owner_, copy.data_, halves.size());
}

void TensorData::release_pages() const {
  if (backing_ == Backing::kFileMapping) release_file_pages(data_, stored_as_bf16() ? size_ / 2 : size_);
}

void TensorData::release_file_pages(const std::byte* data, size_t size) {
  static const auto page = static_cast<uintptr_t>(::sysconf(_SC_PAGESIZE));
  const auto start = reinterpret_cast<uintptr_t>(data);
  const uintptr_t first = (start + page - 1) / page * page, end = (start + size) / page * page;
  // Advice only: a failure leaves the pages where they are.
  if (first < end) ::madvise(reinterpret_cast<void*>(first), end - first, MADV_DONTNEED);
}

const std::byte* TensorData::Widening::widened() {
  std::call_once(once_, [this] {
    auto [owner, bytes] = allocate(count_ * sizeof(float));
    for (size_t i = 0; i < count_; ++i) {
      uint16_t half = 0;
      std::memcpy(&half, halves_ + i * sizeof half, sizeof half);
      const uint32_t bits = uint32_t{half} << 16;  // exact: a bfloat16 is a float's top half
      std::memcpy(bytes + i * sizeof bits, &bits, sizeof bits);
    }
    owner_ = std::move(owner);
    floats_.store(bytes, std::memory_order_release);
  });
  return floats_.load(std::memory_order_acquire);
}

}  // namespace omni::graph
