#include "vision/image_pipeline.h"

#include <algorithm>
#include <limits>

#include "omni/error.h"
#include "vision/image_packer.h"
#include "vision/mask_ops.h"
#include "vision/segmenter.h"
#include "vision/tracker.h"
#include "vision/view_consistency.h"

namespace omni::robot {

struct ImagePipeline::Impl {
  struct View {
    std::vector<cv::Mat> prompt_masks;  // per prompt, tracked from frame to frame
    cv::Mat hand, object, keep;         // unions: hand (dilated), objects; the keep-mask
    cv::Mat hand_raw;                   // undilated hand union
    std::unique_ptr<Tracker> tracker;
    ImagePacker packer;
    bool initialized = false;
    explicit View(int height, int width) : packer(height, width) {}
  };

  MaskMode mode = MaskMode::kBackground;
  std::vector<std::string> prompts;
  std::vector<bool> is_hand;  // per prompt
  std::vector<std::vector<bool>> kept;  // [view][prompt]: the view keeps the prompt
  std::vector<std::string> views;
  int height = 0, width = 0;
  std::unique_ptr<MaskDilation> dilation;
  std::unique_ptr<Segmenter> segmenter;
  std::unique_ptr<ViewConsistency> consistency;
  std::vector<View> state;
  std::vector<cv::Mat> checked_masks;  // headers onto each view's compared mask, for the check
  std::vector<double> mean_iou;
  std::unique_ptr<bool[]> below_flags;
  std::vector<bool> rechecked;  // views re-segmented in this frame's consistency rounds
  // Views whose fresh segmentation disagreed as much as the tracked mask did: the geometry
  // (parallax, occlusion), not drift. Not re-segmented again until they pass once more.
  std::unique_ptr<bool[]> suspended;
  Counters counters;
  std::uint64_t resegment_every = 0;  // frames; 0: track forever (the paper)
  std::uint64_t since_segmentation = 0;

  void segment(std::size_t v, const cv::Mat& bgr) {
    View& view = state[v];
    segmenter->segment(v, bgr, view.prompt_masks);
    view.tracker->reset(bgr);
    view.initialized = true;
  }

  const cv::Mat& compared_mask(std::size_t v) const {
    switch (consistency->compared()) {
      case ViewConsistency::Compared::kObject: return state[v].object;
      case ViewConsistency::Compared::kHand: return state[v].hand;
      case ViewConsistency::Compared::kKeep: break;
    }
    return state[v].keep;
  }

  // The hand and object unions of the prompt masks, the dilation, the keep-mask.
  void compose(std::size_t v, cv::Size size) {
    View& view = state[v];
    view.hand_raw.create(size, CV_8UC1);
    view.object.create(size, CV_8UC1);
    fill_mask(view.hand_raw, 0);
    fill_mask(view.object, 0);
    for (std::size_t p = 0; p < prompts.size(); ++p) {
      if (kept[v][p]) or_into(is_hand[p] ? view.hand_raw : view.object, view.prompt_masks[p]);
    }
    dilation->apply(view.hand_raw, view.hand);
    compose_keep_mask(mode, view.hand, view.object, size, view.keep);
  }
};

ImagePipeline::ImagePipeline(const Params& masking, std::vector<std::string> prompts, std::vector<std::string> views,
                             int height, int width, const std::string& config_dir,
                             const std::vector<std::vector<std::string>>& view_prompts)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (views.empty()) throw ConfigError(masking.path() + ": the pipeline needs at least one view");
  if (height <= 0 || width <= 0) throw ConfigError(masking.path() + ": the model's image size must be positive");
  m.mode = parse_mask_mode(masking, "mode");
  m.prompts = std::move(prompts);
  m.views = std::move(views);
  m.height = height;
  m.width = width;
  check(view_prompts.empty() || view_prompts.size() == m.views.size(), "image pipeline: view prompts for some views only");
  for (std::size_t v = 0; v < m.views.size(); ++v) {
    std::vector<bool> kept(m.prompts.size(), true);
    if (!view_prompts.empty()) {
      for (std::size_t p = 0; p < m.prompts.size(); ++p) {
        kept[p] = std::find(view_prompts[v].begin(), view_prompts[v].end(), m.prompts[p]) != view_prompts[v].end();
      }
      for (const std::string& p : view_prompts[v]) {
        check(std::find(m.prompts.begin(), m.prompts.end(), p) != m.prompts.end(),
              "image pipeline: view '" + m.views[v] + "' keeps '" + p + "', which is not among the prompts");
      }
    }
    m.kept.push_back(std::move(kept));
  }
  const std::int64_t radius = masking.integer("hand_dilation_px", 15);
  if (radius < 0 || radius > 200) masking.fail("hand_dilation_px", "must lie in 0..200");
  m.dilation = std::make_unique<MaskDilation>(static_cast<int>(radius));
  const std::int64_t resegment_every = masking.integer("resegment_every", 0);
  if (resegment_every < 0) masking.fail("resegment_every", "must be 0 (never) or a number of frames");
  m.resegment_every = static_cast<std::uint64_t>(resegment_every);
  const std::vector<std::string> hand_prompts = masking.strings("hand_prompts", {"hand"});
  bool any_hand = false, any_object = false;
  for (const std::string& p : m.prompts) {
    const bool hand = std::find(hand_prompts.begin(), hand_prompts.end(), p) != hand_prompts.end();
    m.is_hand.push_back(hand);
    any_hand = any_hand || hand;
    any_object = any_object || !hand;
  }
  if (m.mode == MaskMode::kHand && !any_hand) {
    masking.fail("mode", "'hand' needs a hand prompt among the task's keep list (hand_prompts: hand)");
  }
  if (m.mode == MaskMode::kObject && !any_object) masking.fail("mode", "'object' needs an object prompt in the task's keep list");
  if (m.mode == MaskMode::kBackground && m.prompts.empty()) masking.fail("mode", "'background' needs prompts (task.keep)");

  const Params segmenter = masking.child("segmenter");
  const Params tracker = masking.child("tracker");
  const Params consistency = masking.child("consistency");
  for (std::size_t v = 0; v < m.views.size(); ++v) m.state.emplace_back(height, width);
  if (m.mode != MaskMode::kNone) {
    m.segmenter = make_segmenter(segmenter, SegmenterContext{m.views, m.prompts, config_dir});
    for (Impl::View& view : m.state) {
      view.tracker = make_tracker(tracker);
      view.prompt_masks.resize(m.prompts.size());
    }
    m.consistency = std::make_unique<ViewConsistency>(
        consistency, m.views, any_object ? ViewConsistency::Compared::kObject : ViewConsistency::Compared::kKeep);
    if (m.consistency->compared() == ViewConsistency::Compared::kObject && !any_object) {
      consistency.fail("masks", "'object' needs an object prompt in the task's keep list");
    }
    if (m.consistency->compared() == ViewConsistency::Compared::kHand && !any_hand) {
      consistency.fail("masks", "'hand' needs a hand prompt in the task's keep list");
    }
  }
  masking.reject_unknown();
  m.checked_masks.resize(m.views.size());
  m.mean_iou.assign(m.views.size(), std::numeric_limits<double>::quiet_NaN());
  m.below_flags = std::make_unique<bool[]>(m.views.size());
  m.rechecked.assign(m.views.size(), false);
  m.suspended = std::make_unique<bool[]>(m.views.size());
  m.counters.last_mean_iou = m.mean_iou;
}

ImagePipeline::~ImagePipeline() = default;
ImagePipeline::ImagePipeline(ImagePipeline&&) noexcept = default;
ImagePipeline& ImagePipeline::operator=(ImagePipeline&&) noexcept = default;

void ImagePipeline::process(std::span<const Frame> frames, std::span<std::uint8_t> out) {
  Impl& m = *impl_;
  const std::size_t n = m.views.size();
  const std::size_t per_view = 3 * static_cast<std::size_t>(m.height) * static_cast<std::size_t>(m.width);
  if (frames.size() != n) {
    throw Error("image pipeline: " + std::to_string(frames.size()) + " frames for " + std::to_string(n) + " views");
  }
  if (out.size() != n * per_view) {
    throw Error("image pipeline: the output has " + std::to_string(out.size()) + " bytes, it needs " +
                std::to_string(n * per_view));
  }
  for (std::size_t v = 0; v < n; ++v) {
    if (frames[v].bgr.empty() || frames[v].bgr.type() != CV_8UC3) {
      throw Error("image pipeline: the frame of view '" + m.views[v] + "' is not a non-empty 8-bit BGR image");
    }
  }
  ++m.counters.frames;

  if (m.mode == MaskMode::kNone) {
    for (std::size_t v = 0; v < n; ++v) {
      Impl::View& view = m.state[v];
      // Nothing else writes the all-keep mask: fill it at the first frame of a size only.
      if (view.keep.size() != frames[v].bgr.size()) compose_keep_mask(MaskMode::kNone, {}, {}, frames[v].bgr.size(), view.keep);
      view.packer.pack(frames[v].bgr, cv::Mat(), out.subspan(v * per_view, per_view));
    }
    return;
  }

  const bool resegment_all = m.resegment_every > 0 && ++m.since_segmentation >= m.resegment_every;
  if (resegment_all) m.since_segmentation = 0;
  for (std::size_t v = 0; v < n; ++v) {
    Impl::View& view = m.state[v];
    const cv::Mat& bgr = frames[v].bgr;
    const bool same_size = !view.keep.empty() && view.keep.size() == bgr.size();
    if (!view.initialized || !same_size || resegment_all) {
      m.segment(v, bgr);
      ++m.counters.segmentations;
    } else {
      view.tracker->track(bgr, view.prompt_masks);
    }
    m.compose(v, bgr.size());
  }

  if (m.consistency->enabled()) {
    for (std::size_t v = 0; v < n; ++v) m.checked_masks[v] = m.compared_mask(v);  // shares the buffers
    const std::span<bool> below(m.below_flags.get(), n);
    const std::span<const bool> suspended(m.suspended.get(), n);
    // The full check is what the counters report; a suspended view that passes is back.
    m.consistency->check(m.checked_masks, m.mean_iou, below);
    std::copy(m.mean_iou.begin(), m.mean_iou.end(), m.counters.last_mean_iou.begin());
    for (std::size_t v = 0; v < n; ++v) m.suspended[v] = m.suspended[v] && below[v];
    // Then: re-segment the worst view below min_iou and check again (without the suspended
    // views), repeatedly. One lost view pulls the others' means down too; they must not be
    // re-segmented for it. A view whose fresh mask still disagrees is suspended.
    std::size_t resegmented = n;
    for (std::size_t round = 0; round <= 2 * n; ++round) {  // each view: a re-segmentation, a suspension
      m.consistency->check(m.checked_masks, m.mean_iou, below, suspended);
      if (resegmented != n && below[resegmented]) {
        m.suspended[resegmented] = true;
        continue;  // check again without it
      }
      std::size_t worst = n;
      for (std::size_t v = 0; v < n; ++v) {
        if (!below[v] || m.rechecked[v] || m.suspended[v]) continue;
        if (worst == n || m.mean_iou[v] < m.mean_iou[worst]) worst = v;
      }
      if (worst == n) break;
      m.rechecked[worst] = true;
      m.segment(worst, frames[worst].bgr);
      m.compose(worst, frames[worst].bgr.size());
      ++m.counters.reinitializations;
      resegmented = worst;
    }
    std::fill(m.rechecked.begin(), m.rechecked.end(), false);
  }

  for (std::size_t v = 0; v < n; ++v) {
    m.state[v].packer.pack(frames[v].bgr, m.state[v].keep, out.subspan(v * per_view, per_view));
  }
}

const cv::Mat& ImagePipeline::mask(std::size_t view) const { return impl_->state.at(view).keep; }

const ImagePipeline::Counters& ImagePipeline::counters() const { return impl_->counters; }

void ImagePipeline::reset() {
  for (Impl::View& view : impl_->state) view.initialized = false;
  impl_->since_segmentation = 0;
  std::fill(impl_->suspended.get(), impl_->suspended.get() + impl_->views.size(), false);
}

}  // namespace omni::robot
