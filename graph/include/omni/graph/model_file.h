// Writing and loading .omni model files (layout: graph/format/model.fbs).
//
// The loader treats every file as hostile: FlatBuffers verifier first, then every size,
// offset, index, dtype and shape is checked, the data checksum compared, the graph
// validated and its shapes re-inferred against the stored ones. Any problem throws an
// omni::Error naming it. Constants alias the memory-mapped file (no copy), those stored as
// bfloat16 too (TensorData::stored_as_bf16).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "omni/graph/graph.h"

namespace omni::graph {

// The newest format this build reads and writes. The writer writes the oldest version that
// holds the graph: 1, or 2 where a constant is stored as bfloat16 (TensorData::stored_as_bf16).
inline constexpr uint32_t kModelFormatVersion = 2;
inline constexpr size_t kTensorAlignment = 64;

// The whole file as bytes.
std::vector<std::byte> serialize_model(const Graph& graph);

// Writes the file durably (omni/durable_file.h: PATH.tmp, fsync, rename): on error nothing
// is left at `path`.
void write_model_file(const Graph& graph, const std::string& path);

// Parses a model from bytes kept alive by `owner`; constants alias those bytes, so they
// must be 64-byte aligned (as an mmap or TensorData buffer is).
Graph parse_model(std::shared_ptr<const void> owner, std::span<const std::byte> bytes);

// mmaps the file read-only and parses it.
Graph read_model_file(const std::string& path);

}  // namespace omni::graph
