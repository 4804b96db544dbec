#include "omni/graph/spatial.h"

#include <algorithm>
#include <string>

#include "omni/error.h"

namespace omni::graph {

namespace {

enum class AutoPad { kNotSet, kSameUpper, kSameLower, kValid };

AutoPad parse_auto_pad(const Node& node) {
  const std::string s = node.attr_string("auto_pad", "NOTSET");
  if (s == "NOTSET") return AutoPad::kNotSet;
  if (s == "SAME_UPPER") return AutoPad::kSameUpper;
  if (s == "SAME_LOWER") return AutoPad::kSameLower;
  if (s == "VALID") return AutoPad::kValid;
  throw Error(node.label() + ": auto_pad must be NOTSET, SAME_UPPER, SAME_LOWER or VALID, not '" + s + "'");
}

// The attribute list `key`, which must hold `count` values in [min_value, kMaxWindowParam];
// `count` copies of `fallback` when the attribute is absent.
std::vector<int64_t> window_attr(const Node& node, const char* key, size_t count, int64_t min_value, int64_t fallback) {
  if (!node.find_attr(key)) return std::vector<int64_t>(count, fallback);
  std::vector<int64_t> v = node.attr_ints(key);
  check(v.size() == count, node.label() + ": attribute '" + key + "' has " + std::to_string(v.size()) +
                               " values, expected " + std::to_string(count));
  for (int64_t x : v) {
    check(x >= min_value && x <= kMaxWindowParam,
          node.label() + ": attribute '" + key + "' value " + std::to_string(x) + " is out of range [" +
              std::to_string(min_value) + ", " + std::to_string(kMaxWindowParam) + "]");
  }
  return v;
}

}  // namespace

std::vector<WindowAxis> window_geometry(const Node& node, const Shape& input, const std::vector<int64_t>& kernel) {
  const size_t rank = input.size();
  check(kernel.size() == rank, node.label() + ": kernel has " + std::to_string(kernel.size()) +
                                   " spatial dims, the input has " + std::to_string(rank));
  const AutoPad auto_pad = parse_auto_pad(node);
  const std::vector<int64_t> strides = window_attr(node, "strides", rank, 1, 1);
  const std::vector<int64_t> dilations = window_attr(node, "dilations", rank, 1, 1);
  const std::vector<int64_t> pads = window_attr(node, "pads", 2 * rank, 0, 0);
  const bool ceil_mode = node.attr_int("ceil_mode", 0) != 0;
  if (auto_pad != AutoPad::kNotSet) {
    check(std::all_of(pads.begin(), pads.end(), [](int64_t p) { return p == 0; }),
          node.label() + ": explicit pads cannot be combined with auto_pad " + node.attr_string("auto_pad", ""));
  }

  std::vector<WindowAxis> axes(rank);
  for (size_t i = 0; i < rank; ++i) {
    WindowAxis& a = axes[i];
    const std::string where = node.label() + ": spatial axis " + std::to_string(i);
    check(kernel[i] >= 1 && kernel[i] <= kMaxWindowParam,
          where + ": kernel size " + std::to_string(kernel[i]) + " is out of range");
    a.input = input[i];
    a.kernel = kernel[i];
    a.stride = strides[i];
    a.dilation = dilations[i];
    const int64_t effective_kernel = (a.kernel - 1) * a.dilation + 1;
    switch (auto_pad) {
      case AutoPad::kNotSet: {
        a.pad_begin = pads[i];
        a.pad_end = pads[i + rank];
        const int64_t padded = a.input + a.pad_begin + a.pad_end;
        check(padded >= effective_kernel, where + ": the dilated kernel (" + std::to_string(effective_kernel) +
                                              ") is larger than the padded input (" + std::to_string(padded) + ")");
        const int64_t span = padded - effective_kernel;
        a.output = (ceil_mode ? (span + a.stride - 1) / a.stride : span / a.stride) + 1;
        // ceil_mode may add a window that starts in the end padding: it sees no input, drop it.
        if (ceil_mode && a.window_start(a.output - 1) >= a.input) --a.output;
        break;
      }
      case AutoPad::kValid:
        check(a.input >= effective_kernel, where + ": the dilated kernel (" + std::to_string(effective_kernel) +
                                               ") is larger than the input (" + std::to_string(a.input) +
                                               ") with auto_pad VALID");
        a.output = (a.input - effective_kernel) / a.stride + 1;
        break;
      case AutoPad::kSameUpper:
      case AutoPad::kSameLower: {
        a.output = (a.input + a.stride - 1) / a.stride;
        const int64_t total = std::max<int64_t>(0, (a.output - 1) * a.stride + effective_kernel - a.input);
        const int64_t small = total / 2;
        a.pad_begin = auto_pad == AutoPad::kSameUpper ? small : total - small;
        a.pad_end = total - a.pad_begin;
        break;
      }
    }
  }
  return axes;
}

Shape window_output_dims(const std::vector<WindowAxis>& axes) {
  Shape out;
  for (const WindowAxis& a : axes) out.push_back(a.output);
  return out;
}

std::vector<WindowAxis> pad_window_rank(std::vector<WindowAxis> axes, size_t rank) {
  check(axes.size() <= rank, "a sliding window over " + std::to_string(axes.size()) +
                                 " spatial dims is more than the supported " + std::to_string(rank));
  axes.insert(axes.begin(), rank - axes.size(), WindowAxis{});
  return axes;
}

}  // namespace omni::graph
