#include "omni/npy.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "omni/error.h"
#include "temp_path.h"

namespace omni {
namespace {

std::vector<uint8_t> bytes_of(const std::string& header, size_t data_bytes) {
  std::string h = header;
  const size_t total = (10 + h.size() + 1 + 63) / 64 * 64;
  h.append(total - 10 - h.size() - 1, ' ');
  h += '\n';
  std::string file = "\x93NUMPY";
  file += '\x01';
  file += '\x00';
  file += static_cast<char>(h.size());
  file += '\x00';
  file += h;
  file.append(data_bytes, '\0');
  return std::vector<uint8_t>(file.begin(), file.end());
}

TEST(Npy, RoundTripsEveryDtype) {
  const std::string path = omni::testing::temp_path("t.npy");
  const std::vector<float> f = {1.5f, -2.0f, 3.0f, 4.0f, 5.0f, 6.0f};
  write_npy(path, DType::kFloat32, {2, 3}, f.data());
  NpyArray a = read_npy(path);
  EXPECT_EQ(a.dtype, DType::kFloat32);
  EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(0, std::memcmp(a.data.data(), f.data(), 24));

  const std::vector<int64_t> i = {7, -9, 11};
  write_npy(path, DType::kInt64, {3}, i.data());
  a = read_npy(path);
  EXPECT_EQ(a.dtype, DType::kInt64);
  EXPECT_EQ(a.shape, (std::vector<int64_t>{3}));

  const int32_t scalar = 42;
  write_npy(path, DType::kInt32, {}, &scalar);
  a = read_npy(path);
  EXPECT_EQ(a.shape, (std::vector<int64_t>{}));
  EXPECT_EQ(a.data.size(), 4u);

  const uint8_t flags[2] = {1, 0};
  write_npy(path, DType::kBool, {2}, flags);
  EXPECT_EQ(read_npy(path).dtype, DType::kBool);
  std::filesystem::remove(path);
}

TEST(Npy, ParsesWhatNumpyWrites) {
  const auto b = bytes_of("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", 24);
  const NpyArray a = parse_npy(b.data(), b.size());
  EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3}));
}

TEST(Npy, RejectsHostileFiles) {
  auto rejects = [](const std::vector<uint8_t>& b, const std::string& fragment) {
    try {
      parse_npy(b.data(), b.size());
      ADD_FAILURE() << "accepted; wanted an error with '" << fragment << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  rejects({1, 2, 3}, "magic");
  rejects(bytes_of("{'descr': '>f4', 'fortran_order': False, 'shape': (2,), }", 8), "unsupported .npy dtype");
  rejects(bytes_of("{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }", 16), "unsupported .npy dtype");
  rejects(bytes_of("{'descr': '<f4', 'fortran_order': True, 'shape': (2,), }", 8), "Fortran");
  rejects(bytes_of("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", 20), "needs 24");
  rejects(bytes_of("{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999999999999,), }", 0), "too large");
  rejects(bytes_of("{'descr': '<f4', 'fortran_order': False, 'shape': (1048576, 1048576, 1048576), }", 0),
          "too many elements");
  rejects(bytes_of("{'descr': '<f4', 'fortran_order': False, 'shape': (-1,), }", 0), "non-numeric");
  rejects(bytes_of("{'descr': '<f4', 'fortran_order': False }", 0), "no 'shape'");
  rejects(bytes_of("{'descr': '|b1', 'fortran_order': False, 'shape': (1,), }", 0), "needs 1");
  auto b = bytes_of("{'descr': '|b1', 'fortran_order': False, 'shape': (1,), }", 1);
  b.back() = 7;
  rejects(b, "bool");
  b = bytes_of("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }", 4);
  b[8] = 0xff;  // header length beyond the file
  rejects(b, "truncated");
  EXPECT_THROW(read_npy("/nonexistent.npy"), Error);
}

TEST(Npy, SurvivesEveryTruncation) {
  const auto b = bytes_of("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", 24);
  for (size_t n = 0; n < b.size(); ++n) EXPECT_THROW(parse_npy(b.data(), n), Error) << n;
}

}  // namespace
}  // namespace omni
