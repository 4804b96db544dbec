#include "record/hdf5_dataset_storage.h"

#include <array>
#include <cstdint>

#include "omni/error.h"
#include "record/hdf5_file_bytes.h"
#include "record/hdf5_handle.h"

namespace omni::robot {

namespace {

// Far beyond a recording's (one chunk per frame), far below what would take long to look up.
constexpr std::uint64_t kMaxChunks = std::uint64_t{1} << 18;
// HDF5's own limit on a chunk.
constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{1} << 32;

using Extent = std::array<hsize_t, H5S_MAX_RANK>;

class StorageCheck {
 public:
  StorageCheck(hid_t dataset, const std::string& path, const std::string& what)
      : dataset_(dataset), path_(path), what_(what) {}

  void run() {
    const H5Handle space(H5Dget_space(dataset_), H5Sclose), type(H5Dget_type(dataset_), H5Tclose),
        properties(H5Dget_create_plist(dataset_), H5Pclose);
    if (!space.valid() || !type.valid() || !properties.valid()) {
      fail("cannot read its dataspace, datatype or creation properties");
    }
    rank_ = H5Sget_simple_extent_ndims(space.get());
    if (rank_ < 0 || rank_ > H5S_MAX_RANK) fail("cannot read its dataspace");
    H5Sget_simple_extent_dims(space.get(), dims_.data(), max_dims_.data());
    element_bytes_ = H5Tget_size(type.get());
    if (element_bytes_ == 0) fail("a datatype of 0 bytes");
    std::uint64_t bytes = element_bytes_;
    for (int i = 0; i < rank_; ++i) {
      if (max_dims_[i] != H5S_UNLIMITED && dims_[i] > max_dims_[i]) fail("a dataspace larger than its maximum");
      if (!multiply(bytes, dims_[i])) fail("a dataspace of more than 2^64 bytes");
    }
    Hdf5FileBytes file(dataset_, path_);
    const H5D_layout_t layout = H5Pget_layout(properties.get());
    switch (layout) {
      case H5D_COMPACT: {
        const hsize_t stored = H5Dget_storage_size(dataset_);
        if (stored != bytes) fail(sizes("compact data of", stored, bytes));
        return;
      }
      case H5D_CONTIGUOUS: {
        const haddr_t address = H5Dget_offset(dataset_);
        H5Eclear2(H5E_DEFAULT);
        if (address == HADDR_UNDEF) return;  // not written yet: a read gives the fill value
        const hsize_t stored = H5Dget_storage_size(dataset_);
        if (stored != bytes) fail(sizes("contiguous data of", stored, bytes));
        if (!file.inside(address, bytes)) fail("its data lies outside the file");
        return;
      }
      case H5D_CHUNKED:
        chunks(properties.get(), file);
        return;
      default:
        fail("layout " + std::to_string(layout) + ": not supported");
    }
  }

 private:
  [[noreturn]] void fail(const std::string& problem) const {
    H5Eclear2(H5E_DEFAULT);
    throw Error(path_ + ": " + what_ + ": " + problem);
  }

  static bool multiply(std::uint64_t& value, std::uint64_t by) { return !__builtin_mul_overflow(value, by, &value); }

  static std::string sizes(const char* stored_what, std::uint64_t stored, std::uint64_t expected) {
    return std::string(stored_what) + " " + std::to_string(stored) + " bytes where its shape needs " +
           std::to_string(expected);
  }

  // Every chunk a read can reach: the grid from the origin in steps of the chunk dimensions,
  // looked up by coordinate as H5Dread does.
  void chunks(hid_t properties, Hdf5FileBytes& file) {
    Extent chunk{};
    if (H5Pget_chunk(properties, rank_, chunk.data()) != rank_) fail("chunks of a rank other than its dataspace's");
    std::uint64_t chunk_bytes = element_bytes_, count = 1;
    for (int i = 0; i < rank_; ++i) {
      if (chunk[i] == 0) fail("a chunk dimension of 0");
      if (max_dims_[i] != H5S_UNLIMITED && chunk[i] > max_dims_[i]) {
        fail("chunk dimension " + std::to_string(i) + " is " + std::to_string(chunk[i]) +
             ", larger than the dataset's fixed " + std::to_string(max_dims_[i]));
      }
      if (!multiply(chunk_bytes, chunk[i]) || chunk_bytes >= kMaxChunkBytes) fail("chunks of 4 GiB or more");
      const std::uint64_t along = dims_[i] / chunk[i] + (dims_[i] % chunk[i] != 0);
      if (!multiply(count, along) || count > kMaxChunks) {
        fail("more than " + std::to_string(kMaxChunks) + " chunks: not supported");
      }
    }
    Extent at{};
    for (std::uint64_t c = 0; c < count; ++c) {
      unsigned filter_mask = 0;
      haddr_t address = HADDR_UNDEF;
      hsize_t stored = 0;
      if (H5Dget_chunk_info_by_coord(dataset_, at.data(), &filter_mask, &address, &stored) < 0) {
        fail("cannot look up chunk " + std::to_string(c) + " in its chunk index");
      }
      if (address != HADDR_UNDEF) {  // HADDR_UNDEF: never written, a read gives the fill value
        if (stored != chunk_bytes) fail(sizes("a chunk of", stored, chunk_bytes));
        if (!file.inside(address, stored)) fail("a chunk lies outside the file");
      }
      for (int i = rank_ - 1; i >= 0; --i) {  // the next chunk, last dimension fastest
        at[i] += chunk[i];
        if (at[i] < dims_[i]) break;
        at[i] = 0;
      }
    }
  }

  hid_t dataset_;
  const std::string& path_;
  const std::string& what_;
  int rank_ = 0;
  Extent dims_{}, max_dims_{};
  std::uint64_t element_bytes_ = 0;
};

}  // namespace

void check_dataset_storage(hid_t dataset, const std::string& path, const std::string& what) {
  StorageCheck(dataset, path, what).run();
}

}  // namespace omni::robot
