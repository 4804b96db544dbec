#include "record/hdf5_file_bytes.h"

#include "omni/error.h"

namespace omni::robot {

std::uint64_t little_endian(const unsigned char* p, std::size_t bytes) {
  std::uint64_t value = 0;
  for (std::size_t i = bytes; i-- > 0;) value = (value << 8) | p[i];
  return value;
}

Hdf5FileBytes::Hdf5FileBytes(hid_t location, const std::string& path) : in_(path, std::ios::binary | std::ios::ate) {
  const hid_t file = H5Iget_file_id(location);
  const hid_t properties = file >= 0 ? H5Fget_create_plist(file) : -1;
  hsize_t user_block = 0;
  const bool sized = properties >= 0 && H5Pget_sizes(properties, &address_bytes_, &length_bytes_) >= 0 &&
                     H5Pget_userblock(properties, &user_block) >= 0;
  if (properties >= 0) H5Pclose(properties);
  if (file >= 0) H5Fclose(file);
  H5Eclear2(H5E_DEFAULT);
  if (!sized) throw Error(path + ": cannot read the HDF5 file's address and length sizes");
  if (address_bytes_ == 0 || address_bytes_ > 8 || length_bytes_ == 0 || length_bytes_ > 8) {
    throw Error(path + ": unsupported HDF5 address/length sizes " + std::to_string(address_bytes_) + "/" +
                std::to_string(length_bytes_));
  }
  if (!in_) throw Error(path + ": cannot reopen the file to check its HDF5 structures");
  file_bytes_ = static_cast<std::uint64_t>(in_.tellg());
  user_block_ = user_block;
}

bool Hdf5FileBytes::undefined(std::uint64_t value) const {
  return address_bytes_ == 8 ? value == ~std::uint64_t{0} : value == (std::uint64_t{1} << (8 * address_bytes_)) - 1;
}

bool Hdf5FileBytes::inside(std::uint64_t address, std::uint64_t count) const {
  const std::uint64_t start = user_block_ + address;
  return start >= address && start <= file_bytes_ && count <= file_bytes_ - start;
}

bool Hdf5FileBytes::read(std::uint64_t address, std::uint64_t count, std::vector<unsigned char>& out) {
  if (!inside(address, count)) return false;
  const std::uint64_t start = user_block_ + address;
  std::vector<unsigned char> bytes(count);
  in_.clear();
  in_.seekg(static_cast<std::streamoff>(start));
  in_.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(count));
  if (!in_) return false;
  out = std::move(bytes);
  return true;
}

}  // namespace omni::robot
