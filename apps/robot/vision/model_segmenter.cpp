// "model": a segmentation network in our model format, run through the public runtime API.
// Input [1, 3, H, W] RGB, uint8 (0..255) or float32 (0..1); output float32 [1, C, H, W],
// one channel per prompt (`channels` names them, default the prompts in order), read as
// probabilities (or logits with `logits: true`) and kept at or above `threshold`.
//   segmenter: {kind: model, file: seg.omni, channels: [hand, apple], threshold: 0.5, logits: false,
//               input: <first input>, output: <first output>, threads: 1}
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "core/config_path.h"
#include "omni/omni.h"
#include "vision/segmenter.h"

namespace omni::robot {

namespace {

class ModelSegmenter final : public Segmenter {
 public:
  ModelSegmenter(const Params& params, const SegmenterContext& context) {
    const std::string file = resolve_config_path(context.config_dir, params.string("file"));
    SessionOptions options;
    const std::int64_t threads = params.integer("threads", 1);
    if (threads < 1 || threads > 64) params.fail("threads", "must lie in 1..64");
    options.threads = static_cast<int>(threads);
    try {
      session_ = std::make_unique<Session>(Session::load(file, options));
    } catch (const omni::Error& e) {
      params.fail("file", "cannot load the segmentation model '" + file + "': " + e.what());
    }
    input_name_ = params.string("input", std::string(session_->input(0).name()));
    output_name_ = params.string("output", std::string(session_->output(0).name()));
    try {
      (void)session_->input(input_name_);
    } catch (const omni::Error& e) {
      params.fail("input", e.what());
    }
    try {
      (void)session_->output(output_name_);
    } catch (const omni::Error& e) {
      params.fail("output", e.what());
    }
    const TensorView in = session_->input(input_name_);
    const TensorView out = session_->output(output_name_);
    const auto shape_in = in.shape();
    if (shape_in.size() != 4 || shape_in[0] != 1 || shape_in[1] != 3 ||
        (in.dtype() != DType::kUInt8 && in.dtype() != DType::kFloat32)) {
      params.fail("file", "the model's input '" + input_name_ + "' must be uint8 or float32 [1, 3, H, W]");
    }
    height_ = static_cast<int>(shape_in[2]);
    width_ = static_cast<int>(shape_in[3]);
    const auto shape_out = out.shape();
    if (shape_out.size() != 4 || shape_out[0] != 1 || shape_out[2] != shape_in[2] || shape_out[3] != shape_in[3] ||
        out.dtype() != DType::kFloat32) {
      params.fail("file", "the model's output '" + output_name_ + "' must be float32 [1, C, H, W] with the input's H, W");
    }
    const std::vector<std::string> channels = params.strings("channels", context.prompts);
    if (static_cast<std::int64_t>(channels.size()) != shape_out[1]) {
      params.fail("channels", "names " + std::to_string(channels.size()) + " channels, the model's output has " +
                                  std::to_string(shape_out[1]));
    }
    for (const std::string& prompt : context.prompts) {
      std::size_t c = 0;
      while (c < channels.size() && channels[c] != prompt) ++c;
      if (c == channels.size()) params.fail("channels", "no output channel for the prompt '" + prompt + "'");
      channel_of_prompt_.push_back(static_cast<int>(c));
    }
    const double threshold = params.number("threshold", 0.5);
    const bool logits = params.flag("logits", false);
    if (!(threshold > 0 && threshold < 1)) params.fail("threshold", "must lie strictly between 0 and 1");
    threshold_ = logits ? std::log(threshold / (1 - threshold)) : threshold;
  }

  void segment(std::size_t, const cv::Mat& bgr, std::span<cv::Mat> masks) override {
    cv::resize(bgr, resized_, cv::Size(width_, height_), 0, 0, cv::INTER_AREA);
    const TensorView in = session_->input(input_name_);
    const std::size_t plane = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
    const bool as_float = in.dtype() == DType::kFloat32;
    std::uint8_t* bytes = as_float ? nullptr : in.values<std::uint8_t>().data();
    float* floats = as_float ? in.values<float>().data() : nullptr;
    for (int y = 0; y < height_; ++y) {
      const cv::Vec3b* row = resized_.ptr<cv::Vec3b>(y);
      for (int x = 0; x < width_; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
        for (std::size_t c = 0; c < 3; ++c) {
          const std::uint8_t v = row[x][2 - c];  // BGR -> RGB planes
          if (as_float) {
            floats[c * plane + i] = static_cast<float>(v) * (1.0f / 255.0f);
          } else {
            bytes[c * plane + i] = v;
          }
        }
      }
    }
    session_->run();
    float* out = session_->output(output_name_).values<float>().data();
    for (std::size_t p = 0; p < masks.size(); ++p) {
      const cv::Mat scores(height_, width_, CV_32F, out + static_cast<std::size_t>(channel_of_prompt_[p]) * plane);
      // Scores are resized, then thresholded: smoother edges than a resized binary mask.
      cv::resize(scores, scores_full_, bgr.size(), 0, 0, cv::INTER_LINEAR);
      cv::compare(scores_full_, threshold_, masks[p], cv::CMP_GE);  // 0/255
    }
  }

 private:
  std::unique_ptr<Session> session_;
  std::string input_name_, output_name_;
  int height_ = 0, width_ = 0;
  std::vector<int> channel_of_prompt_;
  double threshold_ = 0.5;
  cv::Mat resized_, scores_full_;
};

const SegmenterRegistry::Registration registration{
    "model", [](const Params& params, const SegmenterContext& context) -> std::unique_ptr<Segmenter> {
      return std::make_unique<ModelSegmenter>(params, context);
    }};

}  // namespace

}  // namespace omni::robot
