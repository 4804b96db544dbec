// A variable-length string attribute, checked before HDF5 reads it from an untrusted file.
//
// HDF5 keeps the characters of a variable-length string in a "global heap collection"
// elsewhere in the file; the attribute holds only (length, collection address, object index).
// Debian's HDF5 1.10.8 trusts the collection it then loads: a free-space object of size 0
// makes its parser loop forever (H5HG__cache_heap_deserialize; found by the episode_file fuzz
// target, tests/fuzz/regressions/episode_file/global_heap_zero_size_object), an object larger
// than the string's length overflows the buffer it copies into, and an index the collection
// lacks is dereferenced. So the reference is read raw (a conversion that leaves the bytes as
// stored) and the collection it names is walked here first, as the HDF5 file format
// specification (section III.E, "Global Heap") lays it out, with every step bounded.
#pragma once

#include <hdf5.h>

#include <string>

namespace omni::robot {

// Throws omni::Error ("<path>: attribute <name>: <problem>") unless the scalar variable-length
// string attribute `attribute` of the open file `file` (the file at `path`) is null or points
// at a well-formed object of exactly its length in a well-formed collection inside the file.
void check_variable_length_string(hid_t file, hid_t attribute, const std::string& path, const std::string& name);

}  // namespace omni::robot
