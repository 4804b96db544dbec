// A dataset's storage, checked before HDF5 reads rows of it from an untrusted file.
//
// Debian's HDF5 1.10.8 trusts a dataset's layout: it reads a chunk of an unfiltered dataset
// into a buffer of the size the chunk index records, then copies rows out of it at offsets
// its chunk dimensions give. A file whose chunk is smaller than its chunk dimensions say (or
// whose chunk dimensions exceed the dataset's fixed ones) overflows that buffer in H5Dread
// (found by the episode_file fuzz target: tests/fuzz/regressions/episode_file/
// chunk_smaller_than_its_dimensions). So a dataset's storage is checked here first, through
// HDF5's own view of it (the creation properties, the chunk index by coordinate): contiguous
// and compact data of exactly the dataspace's bytes, inside the file; chunks of at least one
// element per dimension, no larger than a fixed dimension, and each stored chunk of exactly
// the chunk's bytes, inside the file. The object header's walk (hdf5_object_header.h) has
// already refused what this cannot check: filters, external files, virtual datasets.
#pragma once

#include <hdf5.h>

#include <string>

namespace omni::robot {

// Throws omni::Error ("<path>: <what>: <problem>") unless the storage of `dataset`, open in
// the file at `path`, passes the checks above.
void check_dataset_storage(hid_t dataset, const std::string& path, const std::string& what);

}  // namespace omni::robot
