#include "viz/png_file.h"

#include <opencv2/imgcodecs.hpp>

#include <cstdint>
#include <string_view>
#include <vector>

#include "omni/durable_file.h"
#include "omni/error.h"

namespace omni::robot {

void write_png(const std::string& path, const cv::Mat& image) {
  std::vector<std::uint8_t> png;
  check(cv::imencode(".png", image, png), path + ": cannot encode the picture");
  write_file_durably(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace omni::robot
