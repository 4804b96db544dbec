// NumPy .npy files (format versions 1.0-3.0, C order, little-endian float32/int64/int32/
// uint8/int8/bool). The reader treats the file as hostile: the header is parsed strictly and
// its shape and the data length checked, with an omni::Error naming any problem.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "omni/dtype.h"

namespace omni {

struct NpyArray {
  DType dtype = DType::kFloat32;
  std::vector<int64_t> shape;
  std::vector<uint8_t> data;  // C-order elements
};

NpyArray read_npy(const std::string& path);
NpyArray parse_npy(const uint8_t* bytes, size_t size);

// Writes durably (omni/durable_file.h: temporary file, fsync, rename).
void write_npy(const std::string& path, DType dtype, const std::vector<int64_t>& shape, const void* data);

}  // namespace omni
