#include "omni/npy.h"

#include <cstring>
#include <fstream>
#include <iterator>

#include "omni/durable_file.h"
#include "omni/error.h"
#include "omni/graph/shape.h"

namespace omni {

namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMaxHeader = 1 << 16;

struct DescrEntry {
  const char* descr;
  DType dtype;
};
constexpr DescrEntry kDescrs[] = {{"<f4", DType::kFloat32}, {"<i8", DType::kInt64}, {"<i4", DType::kInt32},
                                  {"|u1", DType::kUInt8},   {"|i1", DType::kInt8},  {"|b1", DType::kBool}};

// The text after `'key':` in the header dict, with leading spaces skipped.
std::string_view value_of(std::string_view header, std::string_view key) {
  const std::string quoted = "'" + std::string(key) + "'";
  const size_t at = header.find(quoted);
  check(at != std::string_view::npos, "npy header has no '" + std::string(key) + "' entry");
  size_t i = at + quoted.size();
  while (i < header.size() && header[i] == ' ') ++i;
  check(i < header.size() && header[i] == ':', "npy header: malformed '" + std::string(key) + "' entry");
  ++i;
  while (i < header.size() && header[i] == ' ') ++i;
  return header.substr(i);
}

std::vector<int64_t> parse_shape(std::string_view v) {
  check(!v.empty() && v[0] == '(', "npy header: shape is not a tuple");
  const size_t close = v.find(')');
  check(close != std::string_view::npos, "npy header: shape tuple is not closed");
  std::vector<int64_t> shape;
  size_t i = 1;
  while (i < close) {
    while (i < close && (v[i] == ' ' || v[i] == ',')) ++i;
    if (i == close) break;
    check(v[i] >= '0' && v[i] <= '9', "npy header: shape has a non-numeric dimension");
    int64_t d = 0;
    while (i < close && v[i] >= '0' && v[i] <= '9') {
      check(d <= (graph::kMaxElements - 9) / 10, "npy header: dimension too large");
      d = d * 10 + (v[i] - '0');
      ++i;
    }
    shape.push_back(d);
    check(shape.size() <= 16, "npy header: more than 16 dimensions");
  }
  return shape;
}

}  // namespace

NpyArray parse_npy(const uint8_t* bytes, size_t size) {
  check(size >= 10 && std::memcmp(bytes, kMagic, 6) == 0, "not a .npy file (magic missing)");
  const uint8_t major = bytes[6];
  check(major >= 1 && major <= 3, "unsupported .npy version " + std::to_string(major));
  size_t header_len = 0, prefix = 0;
  if (major == 1) {
    header_len = bytes[8] | (bytes[9] << 8);
    prefix = 10;
  } else {
    check(size >= 12, "truncated .npy header");
    header_len = bytes[8] | (bytes[9] << 8) | (bytes[10] << 16) | (size_t{bytes[11]} << 24);
    prefix = 12;
  }
  check(header_len <= kMaxHeader && prefix + header_len <= size, "truncated .npy header");
  const std::string_view header(reinterpret_cast<const char*>(bytes + prefix), header_len);

  NpyArray a;
  const std::string_view descr = value_of(header, "descr");
  bool found = false;
  for (const DescrEntry& e : kDescrs) {
    // Every supported descr is three characters, quoted: '<f4'.
    if (descr.size() >= 5 && descr[0] == '\'' && descr.substr(1, 3) == e.descr && descr[4] == '\'') {
      a.dtype = e.dtype;
      found = true;
    }
  }
  check(found, "unsupported .npy dtype " + std::string(descr.substr(0, descr.find(','))) +
                   " (supported: <f4, <i8, <i4, |u1, |i1, |b1)");
  check(value_of(header, "fortran_order").substr(0, 5) == "False", "Fortran-order .npy files are not supported");
  a.shape = parse_shape(value_of(header, "shape"));
  const size_t bytes_needed = graph::byte_size(a.shape, a.dtype);
  const size_t data_at = prefix + header_len;
  check(size - data_at == bytes_needed, ".npy data holds " + std::to_string(size - data_at) + " bytes, its shape " +
                                            graph::to_string(a.shape) + " needs " + std::to_string(bytes_needed));
  a.data.assign(bytes + data_at, bytes + size);
  if (a.dtype == DType::kBool) {
    for (uint8_t& b : a.data) check(b <= 1, ".npy bool data holds a byte other than 0 or 1");
  }
  return a;
}

NpyArray read_npy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  check(in.good(), "cannot open '" + path + "'");
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    return parse_npy(bytes.data(), bytes.size());
  } catch (const Error& e) {
    throw Error("'" + path + "': " + e.what());
  }
}

void write_npy(const std::string& path, DType dtype, const std::vector<int64_t>& shape, const void* data) {
  const char* descr = nullptr;
  for (const DescrEntry& e : kDescrs) {
    if (e.dtype == dtype) descr = e.descr;
  }
  check(descr != nullptr, "cannot write " + std::string(dtype_name(dtype)) + " as .npy");
  std::string dims;
  for (size_t i = 0; i < shape.size(); ++i) dims += (i ? ", " : "") + std::to_string(shape[i]);
  if (shape.size() == 1) dims += ',';  // Python's one-element tuple: (3,)
  std::string header = "{'descr': '" + std::string(descr) + "', 'fortran_order': False, 'shape': (" + dims + "), }";
  // Pad with spaces so the data starts at a multiple of 64, ending in a newline.
  const size_t total = (10 + header.size() + 1 + 63) / 64 * 64;
  header.append(total - 10 - header.size() - 1, ' ');
  header += '\n';
  const size_t bytes = graph::byte_size(shape, dtype);

  std::string file(kMagic, 6);
  file += {1, 0};  // version 1.0
  file += {static_cast<char>(header.size() & 0xff), static_cast<char>(header.size() >> 8)};
  file += header;
  if (bytes) file.append(static_cast<const char*>(data), bytes);
  write_file_durably(path, file);
}

}  // namespace omni
