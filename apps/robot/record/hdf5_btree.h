// A version 1 B-tree (a group's members, or a chunked dataset's chunks), walked before HDF5
// follows it in an untrusted file.
//
// Debian's HDF5 1.10.8 follows a B-tree's child addresses without checking their levels: a
// node that names itself (or an ancestor) as a child recurses until the stack overflows
// (H5B_find, in H5Dread, H5Dget_chunk_info_by_coord and a group's name lookup). So the tree is
// walked here first, as the HDF5 file format specification (section III.A.1, "Version 1
// B-trees") lays it out: every node is a "TREE" node of the expected type inside the file, its
// entries fit it, each child of a node at level L is a node at level L - 1 (so the walk ends),
// and at most kMaxNodes nodes are visited.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "record/hdf5_file_bytes.h"

namespace omni::robot {

enum class BtreeType : unsigned { kGroup = 0, kChunk = 1 };

// "" if the B-tree rooted at `address` of the file `bytes` passes the checks above, else the
// problem. `key_bytes`: the size of one key (a group's: a length; a chunk's: 8 + 8 x the
// layout's dimensionality).
std::string v1_btree_problem(Hdf5FileBytes& bytes, std::uint64_t address, BtreeType type, std::size_t key_bytes);

}  // namespace omni::robot
