#include "omni/kernels/broadcast.h"

#include "omni/error.h"

namespace omni::kernels {

std::vector<int64_t> broadcast_strides(const graph::Shape& in, const graph::Shape& out) {
  const std::string problem = "shape " + graph::to_string(in) + " does not broadcast to " + graph::to_string(out);
  check(in.size() <= out.size(), problem);
  const std::vector<int64_t> in_strides = graph::strides_of(in);
  const size_t leading = out.size() - in.size();  // dims `in` lacks: broadcast, stride 0
  std::vector<int64_t> strides(out.size(), 0);
  for (size_t d = 0; d < in.size(); ++d) {
    check(in[d] == out[leading + d] || in[d] == 1, problem);
    strides[leading + d] = in[d] == 1 ? 0 : in_strides[d];
  }
  return strides;
}

}  // namespace omni::kernels
