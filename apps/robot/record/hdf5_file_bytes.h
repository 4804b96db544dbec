// An HDF5 file's bytes read directly, for the checks that walk a structure before HDF5 parses
// it (hdf5_global_heap.h, hdf5_object_header.h): HDF5 1.10.8 trusts what it reads, and a
// corrupt file can make it loop, overflow a buffer or ask for terabytes. Every read here is
// bounded by the file's size.
#pragma once

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace omni::robot {

// Little-endian unsigned integer of `bytes` (<= 8) bytes at p, as HDF5 stores them.
std::uint64_t little_endian(const unsigned char* p, std::size_t bytes);

class Hdf5FileBytes {
 public:
  // The file at `path`, open in HDF5 (`location`: the file or an object in it, which gives
  // the sizes of addresses and lengths, and the user block before address 0). Throws
  // omni::Error naming the path where the file cannot be reopened or its sizes are not HDF5's.
  Hdf5FileBytes(hid_t location, const std::string& path);

  std::size_t address_bytes() const { return address_bytes_; }
  std::size_t length_bytes() const { return length_bytes_; }
  // Whether `value` (an address or length field) is HDF5's "undefined address": all ones.
  bool undefined(std::uint64_t value) const;
  // The `count` bytes at HDF5 address `address` into `out`; false (out untouched) where any of
  // them lies outside the file.
  bool read(std::uint64_t address, std::uint64_t count, std::vector<unsigned char>& out);
  // Whether the `count` bytes at HDF5 address `address` all lie inside the file.
  bool inside(std::uint64_t address, std::uint64_t count) const;

 private:
  std::ifstream in_;
  std::uint64_t file_bytes_ = 0;
  std::uint64_t user_block_ = 0;
  std::size_t address_bytes_ = 0, length_bytes_ = 0;
};

}  // namespace omni::robot
