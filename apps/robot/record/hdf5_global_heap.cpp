#include "record/hdf5_global_heap.h"

#include "record/hdf5_file_bytes.h"

#include <cstdint>
#include <cstring>
#include <vector>

#include "omni/error.h"

namespace omni::robot {

namespace {

constexpr char kRawTag[] = "omni: a variable-length reference as stored";

// A soft conversion from a variable-length string to an opaque type of the same size tagged
// kRawTag: the buffer already holds the stored reference, so converting moves nothing.
herr_t keep_stored_bytes(hid_t source, hid_t destination, H5T_cdata_t* cdata, size_t, size_t, size_t, void*, void*,
                         hid_t) {
  if (cdata->command != H5T_CONV_INIT) return 0;
  char* tag = H5Tget_tag(destination);
  const bool ours = tag != nullptr && std::strcmp(tag, kRawTag) == 0;
  H5free_memory(tag);
  if (!ours || H5Tis_variable_str(source) <= 0 || H5Tget_size(source) != H5Tget_size(destination)) return -1;
  cdata->need_bkg = H5T_BKG_NO;
  return 0;
}

void register_keep_stored_bytes() {
  const hid_t string = H5Tcopy(H5T_C_S1);
  const hid_t opaque = H5Tcreate(H5T_OPAQUE, 1);
  const bool made = string >= 0 && opaque >= 0 && H5Tset_size(string, H5T_VARIABLE) >= 0;
  const bool registered =
      made && H5Tregister(H5T_PERS_SOFT, "omni_keep_stored_bytes", string, opaque, keep_stored_bytes) >= 0;
  if (string >= 0) H5Tclose(string);
  if (opaque >= 0) H5Tclose(opaque);
  H5Eclear2(H5E_DEFAULT);
  if (!registered) throw Error("HDF5: cannot register the raw variable-length conversion");
}

constexpr std::uint64_t align8(std::uint64_t n) { return (n + 7) & ~std::uint64_t{7}; }

}  // namespace

void check_variable_length_string(hid_t file, hid_t attribute, const std::string& path, const std::string& name) {
  auto fail = [&](const std::string& problem) -> void {
    H5Eclear2(H5E_DEFAULT);
    throw Error(path + ": attribute " + name + ": " + problem);
  };
  static const bool registered = (register_keep_stored_bytes(), true);
  (void)registered;

  Hdf5FileBytes bytes(file, path);
  const std::size_t address_bytes = bytes.address_bytes(), length_bytes = bytes.length_bytes();

  // The stored reference: sequence length (4 bytes), collection address, object index (4).
  const std::size_t reference_bytes = 4 + address_bytes + 4;
  const hid_t raw = H5Tcreate(H5T_OPAQUE, reference_bytes);
  std::vector<unsigned char> reference(reference_bytes);
  const bool read = raw >= 0 && H5Tset_tag(raw, kRawTag) >= 0 && H5Aread(attribute, raw, reference.data()) >= 0;
  if (raw >= 0) H5Tclose(raw);
  if (!read) fail("cannot read the stored reference");
  const std::uint64_t length = little_endian(reference.data(), 4);
  const std::uint64_t address = little_endian(reference.data() + 4, address_bytes);
  const std::uint64_t index = little_endian(reference.data() + 4 + address_bytes, 4);
  if (address == 0) return;  // a null string: HDF5 reads no heap

  const std::uint64_t header_bytes = align8(8 + length_bytes);  // "GCOL", version, 3 reserved, size
  std::vector<unsigned char> heap;
  if (!bytes.read(address, header_bytes, heap)) {
    fail("the global heap collection at " + std::to_string(address) + " lies outside the file");
  }
  if (std::memcmp(heap.data(), "GCOL", 4) != 0 || heap[4] != 1) {
    fail("no global heap collection (version 1) at " + std::to_string(address));
  }
  const std::uint64_t size = little_endian(heap.data() + 8, length_bytes);
  if (size < header_bytes || !bytes.read(address, size, heap)) {
    fail("the global heap collection's size " + std::to_string(size) + " does not fit the file");
  }

  // Every object: index (2 bytes), reference count (2), reserved (4), size, data padded to 8
  // bytes; index 0 is the free space, whose size includes its header. A tail too short for a
  // header is free space too. HDF5 walks the same way; each step here must move forward and
  // stay inside the collection.
  const std::uint64_t object_header_bytes = align8(8 + length_bytes);
  std::uint64_t found_size = 0;
  bool found = false;
  for (std::uint64_t p = header_bytes; p < size;) {
    if (size - p < object_header_bytes) break;
    const std::uint64_t object_index = little_endian(heap.data() + p, 2);
    const std::uint64_t object_size = little_endian(heap.data() + p + 8, length_bytes);
    if (object_size > size) fail("a global heap object is larger than its collection");
    const std::uint64_t step = object_index > 0 ? object_header_bytes + align8(object_size) : object_size;
    if (step == 0 || step > size - p) fail("a global heap object's size " + std::to_string(object_size) + " is corrupt");
    if (object_index == index && object_index > 0) {
      if (found) fail("the global heap holds object " + std::to_string(index) + " twice");
      found = true;
      found_size = object_size;
    }
    p += step;
  }
  if (!found) fail("the global heap has no object " + std::to_string(index));
  if (found_size != length) {
    fail("the string's length " + std::to_string(length) + " is not its global heap object's size " +
         std::to_string(found_size));
  }
}

}  // namespace omni::robot
