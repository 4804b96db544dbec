// TensorProto -> dtype, shape and bytes: raw_data, the typed data fields, or external data
// read from inside the model's folder. Every size comes from an untrusted file and is checked
// before anything is allocated.
#include <algorithm>
#include <bit>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <optional>
#include <vector>

#include "omni/graph/shape.h"
#include "omni/onnx_import/convert.h"

namespace omni::onnx_import {

static_assert(std::endian::native == std::endian::little, "ONNX raw_data is little-endian; so must the host be");

namespace fs = std::filesystem;

std::string onnx_dtype_name(int32_t onnx_type) {
  if (onnx::TensorProto_DataType_IsValid(onnx_type)) {
    return onnx::TensorProto_DataType_Name(static_cast<onnx::TensorProto_DataType>(onnx_type));
  }
  return "code " + std::to_string(onnx_type);
}

DType dtype_from_onnx(int32_t onnx_type, const std::string& what) {
  switch (onnx_type) {
    case onnx::TensorProto::FLOAT: return DType::kFloat32;
    case onnx::TensorProto::FLOAT16: return DType::kFloat16;
    case onnx::TensorProto::BFLOAT16: return DType::kBFloat16;
    case onnx::TensorProto::INT8: return DType::kInt8;
    case onnx::TensorProto::UINT8: return DType::kUInt8;
    case onnx::TensorProto::INT32: return DType::kInt32;
    case onnx::TensorProto::INT64: return DType::kInt64;
    case onnx::TensorProto::BOOL: return DType::kBool;
    case onnx::TensorProto::UNDEFINED: throw Error(what + ": has no data type");
    default:
      throw UnsupportedError(what + ": ONNX dtype " + onnx_dtype_name(onnx_type) +
                             " is not supported (supported: FLOAT, FLOAT16, BFLOAT16, INT8, UINT8, INT32, INT64, BOOL)");
  }
}

namespace {

// Which typed field holds the elements of each dtype when raw_data is not used.
enum class Field { kFloat, kInt32, kInt64 };

Field field_of(DType dtype) {
  switch (dtype) {
    case DType::kFloat32: return Field::kFloat;
    case DType::kInt64: return Field::kInt64;
    default: return Field::kInt32;  // int32, int8, uint8, bool, and the 16-bit float bits
  }
}

std::optional<uint64_t> parse_uint(const std::string& text) {
  uint64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
  return value;
}

// Reads the external bytes of `proto`, refusing any file outside `model_dir`.
std::vector<std::byte> read_external(const onnx::TensorProto& proto, const std::string& what,
                                     const std::string& model_dir, size_t expected_bytes) {
  if (model_dir.empty()) {
    throw UnsupportedError(what + ": external data is refused here (no model folder to read it from)");
  }
  std::string location;
  std::optional<uint64_t> offset, length;
  for (const onnx::StringStringEntryProto& entry : proto.external_data()) {
    auto number = [&](std::optional<uint64_t>& out) {
      check(!out, what + ": external_data key '" + entry.key() + "' is given twice");
      out = parse_uint(entry.value());
      check(out.has_value(), what + ": external_data " + entry.key() + " '" + entry.value() + "' is not a number");
    };
    if (entry.key() == "location") {
      check(location.empty(), what + ": external_data key 'location' is given twice");
      location = entry.value();
    } else if (entry.key() == "offset") {
      number(offset);
    } else if (entry.key() == "length") {
      number(length);
    }  // "checksum" and unknown keys carry nothing we need
  }
  check(!location.empty(), what + ": external data has no location");
  const fs::path relative(location);
  check(relative.is_relative() && !relative.has_root_name() && !relative.has_root_directory(),
        what + ": external data location '" + location + "' is absolute; only files inside the model's folder are read");
  for (const fs::path& part : relative) {
    check(part != "..", what + ": external data location '" + location +
                            "' leaves the model's folder; only files inside it are read");
  }
  // Resolve symlinks too: the real file must still be inside the real model folder.
  std::error_code ec;
  const fs::path dir = fs::canonical(model_dir, ec);
  check(!ec, what + ": cannot open the model folder '" + model_dir + "': " + ec.message());
  const fs::path file = fs::canonical(dir / relative, ec);
  check(!ec, what + ": cannot open external data file '" + location + "': " + ec.message());
  const auto [dir_end, file_it] = std::mismatch(dir.begin(), dir.end(), file.begin(), file.end());
  check(dir_end == dir.end() && file_it != file.end(),
        what + ": external data location '" + location + "' resolves outside the model's folder");
  check(fs::is_regular_file(file, ec), what + ": external data '" + location + "' is not a regular file");
  const uint64_t file_size = fs::file_size(file, ec);
  check(!ec, what + ": cannot read the size of external data file '" + location + "'");

  const uint64_t start = offset.value_or(0);
  check(start <= file_size, what + ": external data offset " + std::to_string(start) + " is past the end of '" +
                                location + "' (" + std::to_string(file_size) + " bytes)");
  const uint64_t count = length.value_or(file_size - start);
  check(count <= file_size - start, what + ": external data [" + std::to_string(start) + ", +" + std::to_string(count) +
                                        ") runs past the end of '" + location + "' (" + std::to_string(file_size) +
                                        " bytes)");
  check(count == expected_bytes, what + ": external data holds " + std::to_string(count) + " bytes, its type needs " +
                                     std::to_string(expected_bytes));
  std::vector<std::byte> bytes(count);
  std::ifstream in(file, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(start));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(count));
  check(in.good() || count == 0, what + ": reading external data file '" + location + "' failed");
  return bytes;
}

// The int32_data field narrowed to T (how ONNX stores int8, uint8, bool and 16-bit floats).
template <typename T>
graph::TensorData narrow_int32_data(const onnx::TensorProto& proto) {
  std::vector<T> values(static_cast<size_t>(proto.int32_data_size()));
  for (size_t i = 0; i < values.size(); ++i) {
    const int32_t v = proto.int32_data(static_cast<int>(i));
    if constexpr (std::is_same_v<T, bool>) {
      values[i] = v != 0;
    } else {
      values[i] = static_cast<T>(v);
    }
  }
  if constexpr (std::is_same_v<T, bool>) {
    // std::vector<bool> is packed; copy as bytes.
    std::vector<uint8_t> bytes(values.begin(), values.end());
    return graph::TensorData::copy_of(std::span<const uint8_t>(bytes));
  } else {
    return graph::TensorData::copy_of(std::span<const T>(values));
  }
}

graph::TensorData from_typed_fields(const onnx::TensorProto& proto, DType dtype) {
  switch (dtype) {
    case DType::kFloat32: return graph::TensorData::copy_of(std::span<const float>(proto.float_data().data(), proto.float_data_size()));
    case DType::kInt64: return graph::TensorData::copy_of(std::span<const int64_t>(proto.int64_data().data(), proto.int64_data_size()));
    case DType::kInt32: return graph::TensorData::copy_of(std::span<const int32_t>(proto.int32_data().data(), proto.int32_data_size()));
    case DType::kInt8: return narrow_int32_data<int8_t>(proto);
    case DType::kUInt8: return narrow_int32_data<uint8_t>(proto);
    case DType::kBool: return narrow_int32_data<bool>(proto);
    case DType::kFloat16:
    case DType::kBFloat16: return narrow_int32_data<uint16_t>(proto);
  }
  throw Error("unreachable dtype");
}

// Bytes as they come (raw or external), with bools made 0/1 so reading them is defined.
graph::TensorData from_bytes(const std::byte* data, size_t size, DType dtype) {
  if (dtype != DType::kBool) return graph::TensorData::copy_bytes(data, size);
  std::vector<uint8_t> bools(size);
  for (size_t i = 0; i < size; ++i) bools[i] = data[i] != std::byte{0};
  return graph::TensorData::copy_of(std::span<const uint8_t>(bools));
}

}  // namespace

Tensor decode_tensor(const onnx::TensorProto& proto, const std::string& what, const std::string& model_dir) {
  if (proto.has_segment()) throw UnsupportedError(what + ": segmented tensors are not supported");
  Tensor t;
  t.dtype = dtype_from_onnx(proto.data_type(), what);
  t.shape.assign(proto.dims().begin(), proto.dims().end());
  size_t bytes = 0;
  try {
    bytes = graph::byte_size(t.shape, t.dtype);
  } catch (const Error& e) {
    throw Error(what + ": " + e.what());
  }
  const size_t count = bytes / dtype_size(t.dtype);

  const size_t typed_fields = (proto.float_data_size() > 0) + (proto.int32_data_size() > 0) +
                              (proto.int64_data_size() > 0) + (proto.double_data_size() > 0) +
                              (proto.uint64_data_size() > 0) + (proto.string_data_size() > 0);
  if (proto.data_location() == onnx::TensorProto::EXTERNAL) {
    check(!proto.has_raw_data() && typed_fields == 0, what + ": has external data and inline data");
    const std::vector<std::byte> data = read_external(proto, what, model_dir, bytes);
    t.data = from_bytes(data.data(), data.size(), t.dtype);
  } else if (proto.has_raw_data()) {
    check(typed_fields == 0, what + ": has raw_data and a typed data field");
    const std::string& raw = proto.raw_data();
    check(raw.size() == bytes, what + ": raw_data holds " + std::to_string(raw.size()) + " bytes, " +
                                   std::string(dtype_name(t.dtype)) + graph::to_string(t.shape) + " needs " +
                                   std::to_string(bytes));
    t.data = from_bytes(reinterpret_cast<const std::byte*>(raw.data()), raw.size(), t.dtype);
  } else {
    const Field field = field_of(t.dtype);
    const size_t given = field == Field::kFloat   ? static_cast<size_t>(proto.float_data_size())
                         : field == Field::kInt64 ? static_cast<size_t>(proto.int64_data_size())
                                                  : static_cast<size_t>(proto.int32_data_size());
    check(typed_fields == (given > 0 ? 1u : 0u),
          what + ": stores its elements in a data field that does not match its dtype " + std::string(dtype_name(t.dtype)));
    check(given == count, count > 0 && given == 0
                              ? what + ": has no data"
                              : what + ": holds " + std::to_string(given) + " elements, its shape " +
                                    graph::to_string(t.shape) + " needs " + std::to_string(count));
    t.data = from_typed_fields(proto, t.dtype);
  }
  return t;
}

}  // namespace omni::onnx_import
