#include "record/hdf5_btree.h"

#include <cstring>
#include <vector>

namespace omni::robot {

namespace {

// Far beyond an episode's (one chunk per frame, a few hundred per node), far below what
// would take long to read.
constexpr std::uint64_t kMaxNodes = std::uint64_t{1} << 16;
constexpr unsigned kMaxLevel = 64;

class BtreeWalk {
 public:
  BtreeWalk(Hdf5FileBytes& bytes, BtreeType type, std::size_t key_bytes)
      : bytes_(bytes), type_(static_cast<unsigned>(type)), key_bytes_(key_bytes) {}

  // Node: "TREE", type (1), level (1), entries used (2), left and right siblings, then
  // entries + 1 keys interleaved with entries children.
  std::string node(std::uint64_t address, int expected_level) {
    if (++nodes_ > kMaxNodes) return "a B-tree of more than " + std::to_string(kMaxNodes) + " nodes";
    const std::size_t address_bytes = bytes_.address_bytes();
    const std::size_t header = 8 + 2 * address_bytes;
    std::vector<unsigned char> prefix;
    if (!bytes_.read(address, header, prefix) || std::memcmp(prefix.data(), "TREE", 4) != 0 || prefix[4] != type_) {
      return "no B-tree node of type " + std::to_string(type_) + " at " + std::to_string(address);
    }
    const unsigned level = prefix[5];
    if (level > kMaxLevel || (expected_level >= 0 && level != static_cast<unsigned>(expected_level))) {
      return "a B-tree node at level " + std::to_string(level) + " where its parent needs level " +
             std::to_string(expected_level);
    }
    const std::uint64_t entries = little_endian(&prefix[6], 2);
    std::vector<unsigned char> body;
    const std::uint64_t body_bytes = (entries + 1) * key_bytes_ + entries * address_bytes;
    if (!bytes_.read(address + header, body_bytes, body)) return "a B-tree node's entries lie outside the file";
    if (level == 0) return {};
    for (std::uint64_t e = 0; e < entries; ++e) {
      const std::uint64_t child = little_endian(&body[(e + 1) * key_bytes_ + e * address_bytes], address_bytes);
      std::string problem = node(child, static_cast<int>(level) - 1);
      if (!problem.empty()) return problem;
    }
    return {};
  }

 private:
  Hdf5FileBytes& bytes_;
  unsigned type_;
  std::size_t key_bytes_;
  std::uint64_t nodes_ = 0;
};

}  // namespace

std::string v1_btree_problem(Hdf5FileBytes& bytes, std::uint64_t address, BtreeType type, std::size_t key_bytes) {
  if (bytes.undefined(address)) return {};  // no tree yet (a dataset with no chunk written)
  return BtreeWalk(bytes, type, key_bytes).node(address, -1);
}

}  // namespace omni::robot
