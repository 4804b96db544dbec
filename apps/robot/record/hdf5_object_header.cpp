#include "record/hdf5_object_header.h"

#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

#include "omni/error.h"
#include "record/hdf5_btree.h"
#include "record/hdf5_file_bytes.h"

namespace omni::robot {

namespace {

constexpr std::uint64_t align8(std::uint64_t n) { return (n + 7) & ~std::uint64_t{7}; }

// Far beyond any real header (a few hundred bytes), far below what would hurt.
constexpr int kMaxBlocks = 256;
constexpr std::uint64_t kMaxBlockBytes = std::uint64_t{16} << 20;
constexpr int kMaxTypeDepth = 16;
constexpr unsigned kMaxArrayRank = 32;  // H5S_MAX_RANK

// Header message types (format specification IV.A.2).
constexpr unsigned kLinkInfoMessage = 0x02;
constexpr unsigned kDatatypeMessage = 0x03;
constexpr unsigned kExternalFilesMessage = 0x07;
constexpr unsigned kLayoutMessage = 0x08;
constexpr unsigned kFilterPipelineMessage = 0x0b;
constexpr unsigned kAttributeMessage = 0x0c;
constexpr unsigned kContinuationMessage = 0x10;
constexpr unsigned kSymbolTableMessage = 0x11;
constexpr unsigned kAttributeInfoMessage = 0x15;
constexpr unsigned kMessageShared = 0x02;  // message flag: the data is a reference elsewhere

class HeaderWalk {
 public:
  HeaderWalk(hid_t file, const std::string& path, const std::string& what) : bytes_(file, path), path_(path), what_(what) {}

  void run(std::uint64_t address) {
    std::vector<unsigned char> prefix;
    if (!bytes_.read(address, 6, prefix)) fail("the object header at " + std::to_string(address) + " lies outside the file");
    if (std::memcmp(prefix.data(), "OHDR", 4) == 0) {
      version_ = 2;
      run_v2(address, prefix[5]);
    } else if (prefix[0] == 1) {
      version_ = 1;
      run_v1(address);
    } else {
      fail("object header version " + std::to_string(prefix[0]) + " is not HDF5's 1 or 2");
    }
    for (std::size_t i = 0; i < continuations_.size(); ++i) {
      const auto [block_address, length] = continuations_[i];
      std::vector<unsigned char> block = read_block(block_address, length);
      if (version_ == 1) {
        messages_v1(block, 0, block.size());
      } else {
        if (block.size() < 8 || std::memcmp(block.data(), "OCHK", 4) != 0) fail("a continuation block without OCHK");
        messages_v2(block, 4, block.size() - 4);
      }
    }
  }

 private:
  [[noreturn]] void fail(const std::string& problem) const {
    H5Eclear2(H5E_DEFAULT);
    throw Error(path_ + ": " + what_ + ": " + problem);
  }

  std::vector<unsigned char> read_block(std::uint64_t address, std::uint64_t length) {
    if (++blocks_ > kMaxBlocks) fail("more than " + std::to_string(kMaxBlocks) + " header blocks");
    std::vector<unsigned char> block;
    if (length > kMaxBlockBytes || !bytes_.read(address, length, block)) {
      fail("a header block of " + std::to_string(length) + " bytes at " + std::to_string(address) +
           " does not fit the file");
    }
    return block;
  }

  // Version 1: version, reserved, message count (2), reference count (4), header size (4),
  // padding to 16; the messages follow.
  void run_v1(std::uint64_t address) {
    std::vector<unsigned char> prefix;
    if (!bytes_.read(address, 16, prefix)) fail("the object header at " + std::to_string(address) + " lies outside the file");
    const std::vector<unsigned char> block = read_block(address + 16, little_endian(prefix.data() + 8, 4));
    messages_v1(block, 0, block.size());
  }

  // Version 2: "OHDR", version, flags, times (16, flag 0x20), attribute phase change (4, flag
  // 0x10), the size of chunk 0 in 1 << (flags & 3) bytes, the chunk, a checksum.
  void run_v2(std::uint64_t address, unsigned flags) {
    creation_order_ = flags & 0x04;
    const std::uint64_t size_at = 6 + (flags & 0x20 ? 16 : 0) + (flags & 0x10 ? 4 : 0);
    const std::size_t size_bytes = std::size_t{1} << (flags & 3);
    std::vector<unsigned char> prefix;
    if (!bytes_.read(address, size_at + size_bytes, prefix)) fail("the object header lies outside the file");
    const std::uint64_t chunk = little_endian(prefix.data() + size_at, size_bytes);
    const std::uint64_t begin = size_at + size_bytes;
    if (chunk > kMaxBlockBytes) fail("a header chunk of " + std::to_string(chunk) + " bytes");
    const std::vector<unsigned char> block = read_block(address, begin + chunk + 4);
    messages_v2(block, begin, begin + chunk);
  }

  // Version 1 messages: type (2), size (2), flags (1), reserved (3), data.
  void messages_v1(const std::vector<unsigned char>& block, std::size_t p, std::size_t end) {
    while (end - p >= 8) {
      const std::size_t size = little_endian(&block[p + 2], 2);
      if (size > end - p - 8) fail("a header message of " + std::to_string(size) + " bytes overruns its block");
      message(little_endian(&block[p], 2), block[p + 4], &block[p + 8], size);
      p += 8 + size;
    }
  }

  // Version 2 messages: type (1), size (2), flags (1), creation order (2, if the header
  // tracks it), data; a gap shorter than a message header may end a block.
  void messages_v2(const std::vector<unsigned char>& block, std::size_t p, std::size_t end) {
    const std::size_t header = creation_order_ ? 6 : 4;
    while (end - p >= header) {
      const std::size_t size = little_endian(&block[p + 1], 2);
      if (size > end - p - header) fail("a header message of " + std::to_string(size) + " bytes overruns its block");
      message(block[p], block[p + 3], &block[p + header], size);
      p += header + size;
    }
  }

  void message(std::uint64_t type, unsigned flags, const unsigned char* data, std::size_t size) {
    const std::size_t address_bytes = bytes_.address_bytes();
    switch (type) {
      case kContinuationMessage:
        if (size < address_bytes + bytes_.length_bytes()) fail("a continuation message is too short");
        continuations_.emplace_back(little_endian(data, address_bytes),
                                    little_endian(data + address_bytes, bytes_.length_bytes()));
        return;
      case kDatatypeMessage:
        if (flags & kMessageShared) fail("a shared (committed) datatype: not supported");
        datatype(data, size, 0);
        return;
      case kAttributeMessage:
        if (flags & kMessageShared) fail("a shared attribute: not supported");
        attribute(data, size);
        return;
      case kFilterPipelineMessage:
        fail("HDF5 filters (compression): not supported");
      case kExternalFilesMessage:
        fail("data in external files: not supported");
      case kLayoutMessage:
        layout(data, size);
        return;
      case kSymbolTableMessage:  // the group's B-tree, then its local heap (of member names)
        if (size < 2 * address_bytes) fail("a symbol table message is too short");
        btree(little_endian(data, address_bytes), BtreeType::kGroup, bytes_.length_bytes());
        local_heap(little_endian(data + address_bytes, address_bytes));
        return;
      case kLinkInfoMessage:
        refuse_dense_storage(data, size, 8, "link");
        return;
      case kAttributeInfoMessage:
        refuse_dense_storage(data, size, 2, "attribute");
        return;
      default: return;
    }
  }

  // A data layout message (IV.A.2.i): version 1 and 2: version, dimensionality, class, 5
  // reserved bytes, the data's (class 1) or the chunk B-tree's (class 2) address; version 3:
  // version, class, then for class 2 the dimensionality and the B-tree's address; version 4:
  // version, class, then for class 2 flags, dimensionality, the dimensions' byte size, the
  // dimensions, and the chunk index's type. Class 3 is virtual.
  void layout(const unsigned char* data, std::size_t size) {
    if (size < 2) fail("a data layout message is too short");
    const unsigned version = data[0];
    const unsigned klass = version < 3 ? (size > 2 ? data[2] : 0) : data[1];
    if (klass == 3) fail("a virtual dataset (data in other files): not supported");
    if (klass != 2) return;
    const std::size_t address_bytes = bytes_.address_bytes();
    if (version == 4) {
      if (size < 5 || size < 5 + std::size_t{data[3]} * data[4] + 1) fail("a data layout message is too short");
      const unsigned index = data[5 + std::size_t{data[3]} * data[4]];
      if (index != 1 && index != 2) {  // 1: a single chunk, 2: implicit (no index to walk)
        fail("chunk index type " + std::to_string(index) + " (HDF5's latest format): not supported");
      }
      return;
    }
    const std::size_t dims_at = version < 3 ? 1 : 2, address_at = version < 3 ? 8 : 3;
    if (size < address_at + address_bytes) fail("a data layout message is too short");
    btree(little_endian(data + address_at, address_bytes), BtreeType::kChunk, 8 + 8 * std::size_t{data[dims_at]});
  }

  void btree(std::uint64_t address, BtreeType type, std::size_t key_bytes) {
    const std::string problem = v1_btree_problem(bytes_, address, type, key_bytes);
    if (!problem.empty()) fail(problem);
  }

  // A link or attribute info message: version, flags, the maximum creation index (flag 1,
  // `index_bytes` long), the fractal heap's address; a defined one means dense storage.
  void refuse_dense_storage(const unsigned char* data, std::size_t size, std::size_t index_bytes, const char* what) {
    const std::size_t heap_at = size >= 2 && (data[1] & 1) ? 2 + index_bytes : 2;
    if (size < heap_at + bytes_.address_bytes()) fail(std::string("the ") + what + " info message is too short");
    if (!bytes_.undefined(little_endian(data + heap_at, bytes_.address_bytes()))) {
      fail(std::string(what) + "s in dense storage (a fractal heap): not supported");
    }
  }

  // A group's local heap (format specification III.D): "HEAP", version 0, 3 reserved bytes,
  // the data segment's size, the offset of the first free block, the data segment's address.
  // Each free block holds the offset of the next (1: none) and its own size. HDF5 1.10.8
  // follows that list without bound: a cycle in it loops forever, allocating.
  void local_heap(std::uint64_t address) {
    const std::size_t length_bytes = bytes_.length_bytes(), address_bytes = bytes_.address_bytes();
    std::vector<unsigned char> header;
    if (!bytes_.read(address, 8 + 2 * length_bytes + address_bytes, header) ||
        std::memcmp(header.data(), "HEAP", 4) != 0 || header[4] != 0) {
      fail("no local heap (version 0) at " + std::to_string(address));
    }
    const std::uint64_t data_size = little_endian(&header[8], length_bytes);
    const std::uint64_t data_address = little_endian(&header[8 + 2 * length_bytes], address_bytes);
    if (data_size > kMaxBlockBytes) fail("a local heap of " + std::to_string(data_size) + " bytes");
    std::vector<unsigned char> segment;
    if (!bytes_.read(data_address, data_size, segment)) fail("a local heap's data lies outside the file");
    constexpr std::uint64_t kNoFreeBlock = 1;
    std::uint64_t free_block = little_endian(&header[8 + length_bytes], length_bytes);
    for (std::uint64_t blocks = 0; free_block != kNoFreeBlock; ++blocks) {
      // Blocks are disjoint and at least 2 lengths long: more than fit is a cycle.
      if (free_block > data_size || data_size - free_block < 2 * length_bytes ||
          blocks > data_size / (2 * length_bytes)) {
        fail("a local heap's free list is corrupt");
      }
      const std::uint64_t next = little_endian(&segment[free_block], length_bytes);
      const std::uint64_t size = little_endian(&segment[free_block + length_bytes], length_bytes);
      if (size < 2 * length_bytes || size > data_size - free_block) fail("a local heap's free list is corrupt");
      free_block = next;
    }
  }

  // Version, flags (reserved in 1), the sizes of name, datatype and dataspace (2 each), the
  // name encoding (version 3), then the name (NUL-terminated), the datatype, the dataspace (each
  // padded to 8 bytes in version 1), the data. HDF5 decodes each part from where the sizes say
  // it starts, unbounded, and copies the data by the dataspace's points times the datatype's
  // size: every part must fit its size, and the data the message.
  void attribute(const unsigned char* data, std::size_t size) {
    if (size < 9) fail("an attribute message is too short");
    const unsigned version = data[0];
    if (version < 1 || version > 3) fail("attribute message version " + std::to_string(version));
    if (version >= 2 && (data[1] & 0x03)) fail("an attribute with a shared datatype or dataspace: not supported");
    auto padded = [&](std::size_t n) { return version == 1 ? align8(n) : n; };
    const std::size_t name_size = little_endian(data + 2, 2), type_size = little_endian(data + 4, 2),
                      space_size = little_endian(data + 6, 2);
    const std::size_t name_at = version == 3 ? 9 : 8;
    if (name_size == 0 || name_size > size - name_at ||
        std::memchr(data + name_at, 0, name_size) == nullptr) {
      fail("an attribute's name is not a NUL-terminated string inside its message");
    }
    const std::size_t type_at = name_at + padded(name_size), space_at = type_at + padded(type_size),
                      data_at = space_at + padded(space_size);
    if (data_at > size) fail("an attribute's datatype and dataspace overrun its message");
    const std::uint64_t element_bytes = datatype(data + type_at, type_size, 0).size;
    std::uint64_t data_bytes = element_bytes;
    if (__builtin_mul_overflow(data_bytes, dataspace_points(data + space_at, space_size), &data_bytes) ||
        data_bytes > size - data_at) {
      fail("an attribute's data overruns its message");
    }
  }

  // A dataspace message: version, rank, flags, then (version 1) 5 reserved bytes or (version
  // 2) the type (0 scalar, 1 simple, 2 null) before the dimensions, and the maximum dimensions
  // when flag 1 is set, lengths each. Returns the number of points.
  std::uint64_t dataspace_points(const unsigned char* p, std::size_t n) {
    if (n < 4) fail("a dataspace overruns its message");
    const unsigned version = p[0], rank = p[1], flags = p[2];
    if (version < 1 || version > 2) fail("dataspace message version " + std::to_string(version));
    if (rank > kMaxArrayRank) fail("a dataspace of rank " + std::to_string(rank));
    if (version == 2 && p[3] == 2) return 0;  // null
    const std::size_t dims_at = version == 1 ? 8 : 4, length_bytes = bytes_.length_bytes();
    if (dims_at + std::size_t{rank} * length_bytes * (flags & 1 ? 2 : 1) > n) fail("a dataspace overruns its message");
    std::uint64_t points = 1;
    for (unsigned i = 0; i < rank; ++i) {
      if (__builtin_mul_overflow(points, little_endian(p + dims_at + i * length_bytes, length_bytes), &points)) {
        fail("a dataspace of more than 2^64 points");
      }
    }
    return points;
  }

  // The length of a NUL-terminated name at p (n bytes available) with its NUL, padded to 8
  // bytes before datatype version 3.
  std::size_t name_length(const unsigned char* p, std::size_t n, unsigned version) {
    const void* nul = std::memchr(p, 0, n);
    if (!nul) fail("a member name without its NUL inside the datatype");
    const std::size_t length = static_cast<const unsigned char*>(nul) - p + 1;
    return version < 3 ? align8(length) : length;
  }

  struct Datatype {
    std::size_t consumed = 0;  // bytes of the message
    std::uint64_t size = 0;    // bytes of an element
  };

  // A datatype message: class and version (1), class bit field (3), size (4), properties.
  Datatype datatype(const unsigned char* p, std::size_t n, int depth) {
    if (depth > kMaxTypeDepth) fail("datatypes nested more than " + std::to_string(kMaxTypeDepth) + " deep");
    auto need = [&](std::uint64_t bytes) {
      if (bytes > n) fail("a datatype overruns its message");
    };
    need(8);
    const unsigned type_class = p[0] & 0x0f, version = p[0] >> 4;
    const std::uint64_t bits = little_endian(p + 1, 3), size = little_endian(p + 4, 4);
    auto fixed = [&](std::size_t properties) {
      need(8 + properties);
      return Datatype{8 + properties, size};
    };
    switch (type_class) {
      case 0: return fixed(4);   // fixed-point: offset, precision
      case 1: return fixed(12);  // floating-point
      case 2: return fixed(2);   // time
      case 3: return fixed(0);   // string
      case 4: return fixed(4);   // bitfield
      case 5: return fixed(bits & 0xff);  // opaque: its tag
      case 7: return fixed(0);   // reference
      case 6: {  // compound: per member a name, its byte offset, (version 1) array dims, its type
        std::size_t at = 8;
        std::size_t offset_bytes = 1;
        while (offset_bytes < 8 && (size >> (8 * offset_bytes)) != 0) ++offset_bytes;
        for (std::uint64_t m = 0; m < (bits & 0xffff); ++m) {
          need(at + 1);
          at += name_length(p + at, n - at, version);
          at += version < 3 ? 4 : offset_bytes;
          if (version == 1) at += 28;  // dimensionality, reserved, permutation, reserved, 4 sizes
          need(at);
          at += datatype(p + at, n - at, depth + 1).consumed;
        }
        return {at, size};
      }
      case 8: {  // enum: the base type, the member names, their values (base type's size each)
        const Datatype base = datatype(p + 8, n - 8, depth + 1);
        if (base.size != size) {
          fail("an enum of " + std::to_string(size) + " bytes over a base type of " + std::to_string(base.size) +
               " bytes: malformed");
        }
        std::size_t at = 8 + base.consumed;
        const std::uint64_t members = bits & 0xffff;
        for (std::uint64_t m = 0; m < members; ++m) {
          need(at + 1);
          at += name_length(p + at, n - at, version);
        }
        need(at + members * size);
        return {at + members * size, size};
      }
      case 9: {  // variable-length: the base type
        const Datatype base = datatype(p + 8, n - 8, depth + 1);
        return {8 + base.consumed, size};
      }
      case 10: {  // array: rank, (version 2: 3 reserved) sizes, (version 2) permutation, base type
        need(9);
        const unsigned rank = p[8];
        if (rank > kMaxArrayRank) fail("an array datatype of rank " + std::to_string(rank));
        const std::size_t at = version < 3 ? 12 + 8 * std::size_t{rank} : 9 + 4 * std::size_t{rank};
        need(at);
        return {at + datatype(p + at, n - at, depth + 1).consumed, size};
      }
      default: fail("datatype class " + std::to_string(type_class) + " is not HDF5's");
    }
  }

  Hdf5FileBytes bytes_;
  std::string path_, what_;
  int version_ = 1;
  bool creation_order_ = false;
  int blocks_ = 0;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> continuations_;
};

}  // namespace

void check_object_header(hid_t location, const std::string& path, haddr_t address, const std::string& what) {
  HeaderWalk(location, path, what).run(address);
}

}  // namespace omni::robot
