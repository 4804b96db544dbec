// The model-file loader on hostile bytes: parse (FlatBuffers verification, checksums, graph
// validation), then plan a session from what parsed (shape inference, kernel choice, the
// arena under a small cap). omni::Error is the only way to say no.
#include <cstring>
#include <memory>
#include <span>

#include "fuzz_target.h"
#include "omni/graph/model_file.h"
#include "omni/omni.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Constants alias the bytes, 64-byte aligned as an mmap is.
  auto buffer = std::shared_ptr<std::byte[]>(new (std::align_val_t{64}) std::byte[size + 1],
                                             [](std::byte* p) { operator delete[](p, std::align_val_t{64}); });
  if (size) std::memcpy(buffer.get(), data, size);
  try {
    omni::graph::Graph graph = omni::graph::parse_model(buffer, std::span(buffer.get(), size));
    omni::SessionOptions options;
    options.max_arena_bytes = std::size_t{64} << 20;
    omni::Session::from_graph(std::move(graph), options);
  } catch (const omni::Error&) {
  }
  return 0;
}
