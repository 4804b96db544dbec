// An object header (a group's or a dataset's), checked before HDF5 opens the object from an
// untrusted file.
//
// An object header holds the object's messages: its datatype, its attributes (each with a
// datatype of its own), continuation blocks. Debian's HDF5 1.10.8 decodes an enum's values
// into a buffer sized by its base type and then copies them by the enum's own size: a file
// whose enum is larger than its base type overflows the heap in H5Aget_type / H5Dget_type
// (found by the episode_file fuzz target: tests/fuzz/regressions/episode_file/
// enum_larger_than_its_base). So the header is walked here first, as the HDF5 file format
// specification (sections IV.A, "Data Object Headers", and IV.A.2, "Header Messages") lays it
// out, every step bounded by its block, and every datatype in it is checked: its layout fits
// its message, nesting is bounded, and an enum's size is its base type's; an attribute's
// datatype, dataspace and data fit their sizes; a group's local heap (its member names) has a
// free list that ends (1.10.8 follows a cycle there forever); a group's B-tree and a chunked
// dataset's are walked (hdf5_btree.h). What this cannot check, it refuses: attributes and links
// in dense storage (a fractal heap), shared or committed datatypes, the chunk indexes of HDF5's
// latest format (fixed and extensible arrays, v2 B-trees), and a dataset's filters
// (compression: a chunk's decoded size is known only after decoding it), external files and
// virtual layout (data in other files), none of which ACT's, ALOHA's or our recordings use.
#pragma once

#include <hdf5.h>

#include <string>

namespace omni::robot {

// Throws omni::Error ("<path>: <what>: <problem>") unless the object header at `address` in
// the open file of `location` (the file or an object in it; the file is at `path`) passes the
// checks above.
void check_object_header(hid_t location, const std::string& path, haddr_t address, const std::string& what);

}  // namespace omni::robot
