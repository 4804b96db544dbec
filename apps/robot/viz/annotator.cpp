#include "viz/annotator.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "omni/durable_file.h"
#include "omni/error.h"
#include "viz/png_file.h"

namespace omni::robot {

namespace {

// One distinct colour per DOF (hues around the circle), BGR.
cv::Scalar dof_color(int i, int count) {
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(static_cast<double>(i * 180 / std::max(count, 1)), 230, 220));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return {static_cast<double>(c[0]), static_cast<double>(c[1]), static_cast<double>(c[2])};
}

void label(cv::Mat& image, const std::string& text, cv::Point at, double scale = 0.45,
           cv::Scalar color = {255, 255, 255}) {
  // A dark outline keeps the text readable on any background.
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, {0, 0, 0}, 3, cv::LINE_AA);
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, color, 1, cv::LINE_AA);
}

std::string format_number(double v, const char* format = "%.2f") {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, format, v);
  return buffer;
}

constexpr int kPlotHeight = 220;
constexpr double kHeatAlpha = 0.4;
const cv::Scalar kBackgroundTint(90, 40, 0);  // the masked-out background, darkened towards blue

}  // namespace

struct Annotator::Impl {
  std::string output_dir;
  std::vector<std::string> view_names;
  int chunk_size = 0, action_dim = 0;
  bool video = true;
  int snapshot_every = 0;
  double video_fps = 30;
  int tile_width = 320, tile_height = 0;  // tile_height from the first frame's aspect
  cv::VideoWriter writer;  // writes video_tmp (OpenCV's writer wants the .avi extension)
  std::string video_path, video_tmp;
  std::uint64_t video_frames = 0;
  bool finished = false;
  std::vector<std::string> snapshots;
  std::uint64_t added = 0;
  double plot_low = std::numeric_limits<double>::infinity(), plot_high = -std::numeric_limits<double>::infinity();
  // Reused drawing buffers.
  cv::Mat canvas, tile, mask_tile, tint, tinted, heat_small, heat, heat_color;
  std::size_t grid_views = 0;  // fixed by the first tick, so every video frame has one size
  std::vector<std::string> caption;  // drawn on the first frame

  // The caption in a dark band across the bottom of the views, above the plot.
  void draw_caption(int bottom) {
    constexpr double kScale = 0.42;
    constexpr int kLine = 16;
    const int top = std::max(0, bottom - kLine * static_cast<int>(caption.size()) - 6);
    cv::Mat band = canvas(cv::Rect(0, top, canvas.cols, bottom - top));
    band *= 0.3;
    for (std::size_t i = 0; i < caption.size(); ++i) {
      std::string text = caption[i];
      const auto too_wide = [&](const std::string& t) {
        int baseline = 0;
        return cv::getTextSize(t, cv::FONT_HERSHEY_SIMPLEX, kScale, 1, &baseline).width > canvas.cols - 12;
      };
      if (too_wide(text)) {
        while (text.size() > 1 && too_wide(text + "...")) text.pop_back();
        text += "...";
      }
      label(canvas, text, {6, top + kLine * static_cast<int>(i + 1)}, kScale, {255, 255, 180});
    }
  }

  void draw_view(const AnnotatedTick& tick, std::size_t v, cv::Mat target) {
    cv::resize(tick.views[v], tile, target.size(), 0, 0, cv::INTER_LINEAR);
    if (v < tick.masks.size() && !tick.masks[v].empty()) {
      cv::resize(tick.masks[v], mask_tile, target.size(), 0, 0, cv::INTER_NEAREST);
      // Tint what the mask removes (the policy never sees it), outline what it keeps.
      tint.create(tile.size(), tile.type());
      tint.setTo(kBackgroundTint);
      cv::addWeighted(tile, 0.45, tint, 0.55, 0, tinted);
      tinted.copyTo(tile, mask_tile == 0);
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(mask_tile, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      cv::drawContours(tile, contours, -1, {0, 255, 0}, 1, cv::LINE_AA);
    }
    const int h = tick.attention_height, w = tick.attention_width;
    if (h > 0 && w > 0 && tick.attention.size() == tick.views.size() * static_cast<std::size_t>(h * w)) {
      const cv::Mat attention(h, w, CV_32F, const_cast<float*>(tick.attention.data() + v * h * w));
      attention.convertTo(heat_small, CV_8U, 255.0);  // [0, 1] -> [0, 255], saturating
      cv::resize(heat_small, heat, target.size(), 0, 0, cv::INTER_LINEAR);
      cv::applyColorMap(heat, heat_color, cv::COLORMAP_JET);
      cv::addWeighted(tile, 1.0 - kHeatAlpha, heat_color, kHeatAlpha, 0, tile);
    }
    label(tile, v < view_names.size() ? view_names[v] : "view " + std::to_string(v), {6, 18});
    tile.copyTo(target);
  }

  // The predicted chunk over its T steps, one line per DOF; the sent command as a marker at
  // step 0 (the command belongs to this tick). The y range only grows, so the picture does not
  // jump from frame to frame.
  void draw_plot(const AnnotatedTick& tick, cv::Mat panel) {
    panel.setTo(cv::Scalar(255, 255, 255));
    const bool chunk_ok = chunk_size > 0 && action_dim > 0 &&
                          tick.chunk.size() == static_cast<std::size_t>(chunk_size) * action_dim;
    const bool command_ok = tick.command.size() == static_cast<std::size_t>(action_dim);
    auto widen = [&](double v) {
      if (std::isfinite(v)) {
        plot_low = std::min(plot_low, v);
        plot_high = std::max(plot_high, v);
      }
    };
    if (chunk_ok) std::for_each(tick.chunk.begin(), tick.chunk.end(), widen);
    if (command_ok) std::for_each(tick.command.begin(), tick.command.end(), widen);
    double low = plot_low, high = plot_high;
    if (!(low < high)) {
      low = std::isfinite(low) ? low - 1 : -1;
      high = low + 2;
    }
    const int left = 54, right = panel.cols - 12, top = 22, bottom = panel.rows - 24;
    auto x_of = [&](int step) {
      return left + (chunk_size > 1 ? (right - left) * step / (chunk_size - 1) : (right - left) / 2);
    };
    auto y_of = [&](double v) { return static_cast<int>(std::lround(bottom - (v - low) / (high - low) * (bottom - top))); };
    cv::rectangle(panel, {left, top}, {right, bottom}, {180, 180, 180}, 1);
    for (int i = 0; i <= 4; ++i) {
      const double v = low + (high - low) * i / 4;
      cv::line(panel, {left, y_of(v)}, {right, y_of(v)}, {230, 230, 230}, 1);
      cv::putText(panel, format_number(v), {4, y_of(v) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.35, {60, 60, 60}, 1,
                  cv::LINE_AA);
    }
    cv::putText(panel,
                "tick " + std::to_string(tick.tick) + "  t=" + format_number(to_seconds(tick.stamp), "%.3f") +
                    " s   predicted chunk (lines), command (o)",
                {left, 15}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1, cv::LINE_AA);
    cv::putText(panel, "step 0", {left - 10, panel.rows - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.35, {60, 60, 60}, 1);
    cv::putText(panel, "step " + std::to_string(std::max(chunk_size - 1, 0)), {right - 40, panel.rows - 8},
                cv::FONT_HERSHEY_SIMPLEX, 0.35, {60, 60, 60}, 1);
    for (int d = 0; d < action_dim; ++d) {
      const cv::Scalar color = dof_color(d, action_dim);
      if (chunk_ok) {
        for (int s = 1; s < chunk_size; ++s) {
          const double a = tick.chunk[(s - 1) * action_dim + d], b = tick.chunk[s * action_dim + d];
          if (std::isfinite(a) && std::isfinite(b)) {
            cv::line(panel, {x_of(s - 1), y_of(a)}, {x_of(s), y_of(b)}, color, 1, cv::LINE_AA);
          }
        }
      }
      if (command_ok && std::isfinite(tick.command[d])) {
        cv::circle(panel, {x_of(0), y_of(tick.command[d])}, 4, color, 2, cv::LINE_AA);
      }
    }
  }

  void compose(const AnnotatedTick& tick) {
    const std::size_t views = tick.views.size();
    if (tile_height == 0) {
      grid_views = view_names.empty() ? views : view_names.size();
      const cv::Mat& first = tick.views.front();
      tile_height = std::max(16, static_cast<int>(std::lround(static_cast<double>(tile_width) * first.rows / first.cols)));
    }
    const int columns = static_cast<int>(std::min<std::size_t>(grid_views, 3));
    const int rows = (static_cast<int>(grid_views) + columns - 1) / columns;
    canvas.create(rows * tile_height + kPlotHeight, columns * tile_width, CV_8UC3);
    canvas.setTo(cv::Scalar(0, 0, 0));
    for (std::size_t v = 0; v < views && v < static_cast<std::size_t>(rows * columns); ++v) {
      const int r = static_cast<int>(v) / columns, c = static_cast<int>(v) % columns;
      draw_view(tick, v, canvas(cv::Rect(c * tile_width, r * tile_height, tile_width, tile_height)));
    }
    draw_plot(tick, canvas(cv::Rect(0, rows * tile_height, canvas.cols, kPlotHeight)));
    if (added == 0 && !caption.empty()) draw_caption(rows * tile_height);
  }
};

Annotator::Annotator(const Params& outputs, const std::string& output_dir, std::vector<std::string> view_names,
                     int chunk_size, int action_dim)
    : impl_(std::make_unique<Impl>()) {
  Impl& a = *impl_;
  a.output_dir = output_dir;
  a.view_names = std::move(view_names);
  a.chunk_size = chunk_size;
  a.action_dim = action_dim;
  a.video = outputs.flag("video", true);
  const std::int64_t every = outputs.integer("snapshot_every", 30);
  if (every < 0) outputs.fail("snapshot_every", "must be 0 (none) or a positive number of ticks");
  a.snapshot_every = static_cast<int>(every);
  a.video_fps = outputs.number("video_fps", 30);
  if (!(a.video_fps > 0 && a.video_fps <= 1000)) outputs.fail("video_fps", "must be in (0, 1000]");
  const std::int64_t tile = outputs.integer("tile_width", 320);
  if (tile < 32 || tile > 4096) outputs.fail("tile_width", "must be 32..4096 pixels");
  a.tile_width = static_cast<int>(tile);
  std::error_code ec;
  std::filesystem::create_directories(output_dir, ec);
  check(!ec, output_dir + ": cannot create the output folder (" + ec.message() + ")");
}

Annotator::~Annotator() {
  if (impl_->finished) return;
  try {
    finish();
  } catch (const Error& e) {  // an error path already: the video's own error is secondary
    std::fprintf(stderr, "omni-robot: %s\n", e.what());
  }
}

void Annotator::set_first_frame_caption(std::vector<std::string> lines) { impl_->caption = std::move(lines); }

void Annotator::add(const AnnotatedTick& tick) {
  Impl& a = *impl_;
  if (tick.views.empty()) return;
  for (const cv::Mat& view : tick.views) {
    check(view.type() == CV_8UC3 && !view.empty(), "annotator: every view must be a BGR CV_8UC3 image");
  }
  a.compose(tick);
  if (a.video) {
    if (!a.writer.isOpened() && a.video_path.empty()) {
      a.video_path = (std::filesystem::path(a.output_dir) / "annotated.avi").string();
      a.video_tmp = (std::filesystem::path(a.output_dir) / "annotated.tmp.avi").string();
      // OpenCV's own MJPEG writer: always built in, no FFmpeg/GStreamer needed.
      a.writer.open(a.video_tmp, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                    a.video_fps, a.canvas.size());
      check(a.writer.isOpened(), a.video_path + ": cannot open the MJPG video writer");
    }
    if (a.writer.isOpened()) {
      a.writer.write(a.canvas);
      ++a.video_frames;
    }
  }
  if (a.snapshot_every > 0 && a.added % static_cast<std::uint64_t>(a.snapshot_every) == 0) {
    char name[64];
    std::snprintf(name, sizeof name, "snapshot_%06llu.png", static_cast<unsigned long long>(tick.tick));
    const std::string path = (std::filesystem::path(a.output_dir) / name).string();
    write_png(path, a.canvas);
    a.snapshots.push_back(path);
  }
  ++a.added;
}

std::vector<std::string> Annotator::finish() {
  Impl& a = *impl_;
  std::vector<std::string> paths;
  if (!a.finished && a.writer.isOpened()) {
    a.writer.release();
    // OpenCV's writer reports no write error (a full disk leaves a cut file): read the index
    // back, which the writer puts last, and count the frames.
    cv::VideoCapture written(a.video_tmp, cv::CAP_OPENCV_MJPEG);
    const bool whole = written.isOpened() &&
                       written.get(cv::CAP_PROP_FRAME_COUNT) == static_cast<double>(a.video_frames);
    written.release();
    if (!whole) {
      std::remove(a.video_tmp.c_str());
      a.finished = true;
      throw Error(a.video_path + ": cannot write the video (the file came out short: disk full?)");
    }
    publish_file_durably(a.video_tmp, a.video_path);
  }
  a.finished = true;
  if (!a.video_path.empty()) paths.push_back(a.video_path);
  paths.insert(paths.end(), a.snapshots.begin(), a.snapshots.end());
  return paths;
}

void write_latency_histogram(const std::string& png_path,
                             const std::vector<std::pair<std::string, std::vector<double>>>& series_ms) {
  constexpr int kWidth = 720, kPanel = 170, kBins = 40;
  const int panels = static_cast<int>(std::max<std::size_t>(series_ms.size(), 1));
  cv::Mat image(panels * kPanel, kWidth, CV_8UC3, cv::Scalar(255, 255, 255));
  if (series_ms.empty()) {
    cv::putText(image, "no latency samples", {20, kPanel / 2}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 0, 0}, 1, cv::LINE_AA);
  }
  std::vector<double> values;
  for (std::size_t p = 0; p < series_ms.size(); ++p) {
    const auto& [name, samples] = series_ms[p];
    cv::Mat panel = image(cv::Rect(0, static_cast<int>(p) * kPanel, kWidth, kPanel));
    values.clear();
    for (double v : samples) {
      if (std::isfinite(v)) values.push_back(v);
    }
    std::sort(values.begin(), values.end());
    const int left = 60, right = kWidth - 20, top = 26, bottom = kPanel - 30;
    cv::rectangle(panel, {left, top}, {right, bottom}, {180, 180, 180}, 1);
    if (values.empty()) {
      cv::putText(panel, name + ": no samples", {left, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
      continue;
    }
    auto quantile = [&](double q) { return values[static_cast<std::size_t>(q * static_cast<double>(values.size() - 1))]; };
    const double low = values.front();
    double high = values.back();
    if (!(high > low)) high = low + 1e-3;
    std::vector<int> counts(kBins, 0);
    for (double v : values) {
      counts[std::min(kBins - 1, static_cast<int>((v - low) / (high - low) * kBins))] += 1;
    }
    const int peak = *std::max_element(counts.begin(), counts.end());
    const double bin_width = static_cast<double>(right - left) / kBins;
    for (int b = 0; b < kBins; ++b) {
      const int height = static_cast<int>(std::lround(static_cast<double>(counts[b]) / peak * (bottom - top)));
      const int x0 = left + static_cast<int>(b * bin_width), x1 = left + static_cast<int>((b + 1) * bin_width) - 1;
      if (height > 0) cv::rectangle(panel, {x0, bottom - height}, {std::max(x0, x1), bottom}, {200, 120, 40}, cv::FILLED);
    }
    auto x_of = [&](double v) { return left + static_cast<int>(std::lround((v - low) / (high - low) * (right - left))); };
    const double p50 = quantile(0.5), p99 = quantile(0.99);
    cv::line(panel, {x_of(p50), top}, {x_of(p50), bottom}, {0, 160, 0}, 1);
    cv::line(panel, {x_of(p99), top}, {x_of(p99), bottom}, {0, 0, 220}, 1);
    cv::putText(panel,
                name + "  n=" + std::to_string(values.size()) + "  p50 " + format_number(p50, "%.4g") + "  p99 " +
                    format_number(p99, "%.4g") + "  max " + format_number(values.back(), "%.4g") + " ms",
                {left, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
    cv::putText(panel, "count " + std::to_string(peak), {4, top + 10}, cv::FONT_HERSHEY_SIMPLEX, 0.35, {60, 60, 60}, 1);
    for (int i = 0; i <= 4; ++i) {
      const double v = low + (high - low) * i / 4;
      cv::putText(panel, format_number(v, "%.4g"), {x_of(v) - 18, bottom + 14}, cv::FONT_HERSHEY_SIMPLEX, 0.35,
                  {60, 60, 60}, 1, cv::LINE_AA);
    }
    cv::putText(panel, "ms", {right - 16, bottom + 26}, cv::FONT_HERSHEY_SIMPLEX, 0.35, {60, 60, 60}, 1);
  }
  const std::filesystem::path parent = std::filesystem::path(png_path).parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
  }
  write_png(png_path, image);
}

}  // namespace omni::robot
