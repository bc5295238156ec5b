#include "one_pass_animation.hpp"

#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app_common.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/retarget/gltf_animation.hpp"
#include "facetrack/retarget/landmark_model_3d.hpp"
#include "facetrack/retarget/sequence_timeline.hpp"

namespace facetrack::apps {

namespace {

SequenceRetargeter make_retargeter(const Avatar& avatar, const VideoModeOptions& options) {
  const LandmarkModel3D model = LandmarkModel3D::load(beside_avatar(options.avatar, "ibug68_mean_neutral.txt"),
                                                      beside_avatar(options.avatar, "ibug68_identity_basis.txt"));
  AnimationPrior prior;
  if (options.retarget.retarget.prior_weight > 0)
    prior =
        AnimationPrior::read(ModelFile::load(options.prior.empty() ? default_animation_prior_path() : options.prior));
  return SequenceRetargeter(avatar, model, prior, options.retarget);
}

}  // namespace

OnePassAnimation::OnePassAnimation(const VideoModeOptions& options, StagedOutputs& staged)
    : options_(options),
      staged_(staged),
      avatar_(load_avatar(options.avatar)),
      retargeter_(make_retargeter(avatar_, options)),
      live_(static_cast<std::size_t>(avatar_.num_blendshapes()), options.live_face) {
  std::fprintf(stderr, "ft-track: avatar %s, %d blendshapes\n", avatar_.source().c_str(), avatar_.num_blendshapes());
  if (options.retarget.neutral_frame >= 0)
    std::fprintf(stderr, "ft-track: the neutral face is frame %d; the frames before it are held back\n",
                 options.retarget.neutral_frame);
  else if (options.retarget.mode == CalibrationMode::Live)
    std::fprintf(stderr,
                 "ft-track: live calibration: coefficients from the first tracked frame, the neutral face refined "
                 "over its first %g s%s\n",
                 options.retarget.live_window_seconds,
                 options.is_camera() ? " (look at the camera with a relaxed face; c in the window recalibrates)" : "");
  else
    std::fprintf(stderr, "ft-track: the neutral face is calibrated on the first %g s, held back until then\n",
                 options.retarget.neutral.search_seconds);
  if (options.vmc) {
    vmc_ = std::make_unique<VmcSender>(options.vmc_options, avatar_.names());
    std::fprintf(stderr, "ft-track: sending VMC to %s:%d\n", options.vmc_options.receiver.host.c_str(),
                 options.vmc_options.receiver.port);
  }
  if (!options.livelink_csv.empty())
    livelink_ = std::make_unique<LiveLinkCsvWriter>(staged_.stage(options.livelink_csv), avatar_.names());
}

OnePassAnimation::~OnePassAnimation() = default;

void OnePassAnimation::push(FrameResult row, const cv::Mat& bgr, double fps,
                            std::chrono::steady_clock::time_point captured, TrackingCsvWriter& csv) {
  if (!options_.render.empty()) {
    if (!render_) {
      SideBySideWriter::check_frame_size(options_.render, bgr.size());  // the user's name in the error
      render_ = std::make_unique<SideBySideWriter>(staged_.stage(options_.render), avatar_, bgr.size(), fps);
    }
    cv::Mat small;
    cv::resize(bgr, small, render_->panel_size(), 0, 0, cv::INTER_AREA);
    // Held as JPEG: the calibration window of a file (30 s) would otherwise hold gigabytes of
    // HD frames until its K0 is known; the side-by-side video is lossy anyway.
    cv::imencode(".jpg", small, pending_frames_[row.frame], {cv::IMWRITE_JPEG_QUALITY, 95});
  }
  if (vmc_) captured_[row.frame] = captured;
  write(retargeter_.push(std::move(row)), csv);
}

void OnePassAnimation::send_live(const FrameResult& row) {
  const LiveFace& face = live_.update(row);
  if (vmc_) {
    vmc_->send(face);
    const auto it = captured_.find(row.frame);
    if (it != captured_.end()) {
      latency_.add(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - it->second).count());
      captured_.erase(it);
    }
  }
  if (livelink_) livelink_->write(face);
}

void OnePassAnimation::write(const std::vector<FrameResult>& ready, TrackingCsvWriter& csv) {
  for (const auto& row : ready) {
    send_live(row);  // first: the bundle's latency is what a receiving application sees
    csv.write(row);
    if (!options_.gltf.empty() && has_coefficients(row)) {
      FrameResult keyframe = row;
      keyframe.shape.resize(0, 2);  // the landmarks are not needed for the keyframes
      keyframes_.push_back(std::move(keyframe));
    }
    if (!render_) continue;
    const auto it = pending_frames_.find(row.frame);
    render_->write(cv::imdecode(it->second, cv::IMREAD_COLOR), &row);
    pending_frames_.erase(it);
  }
}

void OnePassAnimation::finish(TrackingCsvWriter& csv) {
  write(retargeter_.finish(), csv);
  if (render_) render_->close();
  if (livelink_) livelink_->close();
  if (!options_.gltf.empty()) {
    GltfExportOptions gltf;
    gltf.head_node = options_.gltf_head_node;
    if (is_gltf_file(options_.avatar)) gltf.avatar_file = options_.avatar;
    write_gltf_animation(staged_.stage(options_.gltf), avatar_, keyframe_animation(keyframes_, avatar_.names()), gltf);
  }
  const auto& stats = retargeter_.statistics();
  std::fprintf(stderr,
               "ft-track: %s; %d frames retargeted (%d of %d blendshapes solved), %d solves failed, reprojection RMS "
               "%.2f px\n",
               retargeter_.calibration_report().c_str(), stats.retargeted, retargeter_.num_solved(),
               avatar_.num_blendshapes(), stats.failed_solves, stats.rms_error);
  if (vmc_) {
    const VmcStatistics& sent = vmc_->statistics();
    std::fprintf(stderr,
                 "ft-track: VMC: %d bundles sent, %d refused by the system%s%s; latency from capture to bundle sent: "
                 "median %.2f ms, p99 %.2f ms, max %.2f ms (%d frames)\n",
                 sent.bundles, sent.send_failures, sent.send_failures ? " (last: " : "",
                 sent.send_failures ? (sent.last_error + ")").c_str() : "", latency_.quantile(0.5),
                 latency_.quantile(0.99), latency_.max(), latency_.count());
  }
}

}  // namespace facetrack::apps
