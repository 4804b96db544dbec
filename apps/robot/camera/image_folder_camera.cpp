// "images": the image files of a folder in name order (.png, .jpg, .jpeg, .bmp, .tif,
// .tiff); at the end the source ends, or starts over with `loop: true`. Grey or BGRA files
// are converted to BGR.
//   cameras: - {name: cam_high, source: images, path: frames/high, loop: false}
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "camera/camera.h"
#include "core/config_path.h"
#include "omni/error.h"

namespace omni::robot {

namespace {

bool is_image_file(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" || ext == ".tiff";
}

class ImageFolderCamera final : public Camera {
 public:
  ImageFolderCamera(const Params& params, const CameraContext& context)
      : name_(params.string("name")), folder_(resolve_config_path(context.config_dir, params.string("path"))),
        loop_(params.flag("loop", false)) {
    std::error_code error;
    if (!std::filesystem::is_directory(folder_, error)) params.fail("path", "'" + folder_ + "' is not a folder");
    for (const auto& entry : std::filesystem::directory_iterator(folder_, error)) {
      if (entry.is_regular_file() && is_image_file(entry.path())) files_.push_back(entry.path().string());
    }
    if (error) params.fail("path", "cannot list the folder '" + folder_ + "': " + error.message());
    if (files_.empty()) params.fail("path", "the folder '" + folder_ + "' has no image files (.png, .jpg, .bmp, .tif)");
    std::sort(files_.begin(), files_.end());
  }

  std::string_view name() const override { return name_; }

  bool grab(Nanos now, Frame& frame) override {
    if (next_ == files_.size()) {
      if (!loop_) return false;
      next_ = 0;
    }
    const std::string& file = files_[next_++];
    // imread always returns a fresh image (its decoders allocate anyway); the frame's own
    // buffer is reused.
    decoded_ = cv::imread(file, cv::IMREAD_COLOR);
    if (decoded_.empty()) throw Error("camera '" + name_ + "': cannot read the image '" + file + "'");
    decoded_.copyTo(frame.bgr);
    frame.stamp = now;
    frame.sequence = delivered_++;
    return true;
  }

 private:
  std::string name_, folder_;
  bool loop_ = false;
  std::vector<std::string> files_;
  std::size_t next_ = 0;
  cv::Mat decoded_;
  std::uint64_t delivered_ = 0;
};

const CameraRegistry::Registration registration{
    "images", [](const Params& params, const CameraContext& context) -> std::unique_ptr<Camera> {
      return std::make_unique<ImageFolderCamera>(params, context);
    }};

}  // namespace

}  // namespace omni::robot
