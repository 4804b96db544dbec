// Constants with the same dtype, shape and bytes become one value: every use of a later copy
// reads the first, and the copies go. Exporters share one weight between several nodes (tied
// decoder layers), and passes that derive a constant per use (a folded Transpose of each
// use's weight, a fused layer's own packed copy) multiply it again; the model file then stores
// each distinct constant once. Constants that are graph outputs keep their own value (and name).
#include <cstring>
#include <unordered_map>

#include "omni/graph/passes.h"
#include "pass_util.h"

namespace omni::graph {
namespace {

// FNV-1a over the bytes: a bucket key; equal constants are then compared byte for byte.
uint64_t content_hash(const Value& v) {
  uint64_t h = 1469598103934665603ull ^ static_cast<uint64_t>(v.dtype);
  for (int64_t d : v.shape) h = (h ^ static_cast<uint64_t>(d)) * 1099511628211ull;
  const std::byte* bytes = v.constant->data();
  for (size_t i = 0; i < v.constant->size(); ++i) h = (h ^ static_cast<uint64_t>(bytes[i])) * 1099511628211ull;
  return h;
}

bool same_constant(const Value& a, const Value& b) {
  return a.dtype == b.dtype && a.shape == b.shape && a.constant->size() == b.constant->size() &&
         std::memcmp(a.constant->data(), b.constant->data(), a.constant->size()) == 0;
}

}  // namespace

int deduplicate_constants(Graph& graph) {
  std::vector<bool> is_output(graph.values.size(), false);
  for (ValueId id : graph.outputs) is_output[static_cast<size_t>(id)] = true;
  std::unordered_map<uint64_t, std::vector<ValueId>> kept;  // by content hash
  std::vector<ValueId> first_copy(graph.values.size(), kNoValue);
  int merged = 0;
  for (size_t i = 0; i < graph.values.size(); ++i) {
    const Value& v = graph.values[i];
    if (!v.is_constant() || is_output[i]) continue;
    std::vector<ValueId>& bucket = kept[content_hash(v)];
    for (ValueId k : bucket) {
      if (same_constant(graph.value(k), v)) {
        first_copy[i] = k;
        ++merged;
        break;
      }
    }
    if (first_copy[i] == kNoValue) bucket.push_back(static_cast<ValueId>(i));
  }
  if (merged == 0) return 0;
  for (Node& node : graph.nodes) {
    for (ValueId& input : node.inputs) {
      if (input != kNoValue && first_copy[static_cast<size_t>(input)] != kNoValue) input = first_copy[static_cast<size_t>(input)];
    }
  }
  passes::drop_unused_values(graph);
  return merged;
}

}  // namespace omni::graph
