// The face detector's stages on labelled images: which stage finds each face (matched to its
// landmarks as the initialiser's training matches them), and the detector's processor time per
// image, with and without the HOG fallback.
//
//   build/bin/bench_detector [--data ROOT] [--list data/300w-train-dev.txt] [--hog-upsample-max-side N]
//                            [--calibrate]
//
// --calibrate also runs dlib's HOG detector on every image (as the fallback runs it: on the image
// shrunk to FaceDetectorOptions::max_image_side) and prints how the frontal cascade's box differs
// from the HOG box on the faces where both find the face: the scale (cascade width / HOG width)
// and the centre's offset in HOG box widths, the figures behind cascade_box_from_hog.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <opencv2/imgproc.hpp>

#include "cli_options.hpp"
#include "facetrack/core/dataset.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/track/face_detector.hpp"
#include "facetrack/track/face_initialiser.hpp"
#include "hog_face_detector.hpp"

using namespace facetrack;

namespace {

double processor_ms(std::clock_t since) {
  return 1000.0 * static_cast<double>(std::clock() - since) / CLOCKS_PER_SEC;
}

struct Summary {
  double mean = 0, median = 0, sd = 0;
};

Summary summarise(std::vector<double> v) {
  Summary s;
  if (v.empty()) return s;
  for (double x : v) s.mean += x / v.size();
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean) / v.size();
  s.sd = std::sqrt(s.sd);
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  s.median = v[v.size() / 2];
  return s;
}

// Which stage of the default detector found each face, and its time per image; the cascades
// alone for comparison.
void stages(const Dataset& dataset, const FaceDetectorOptions& options) {
  FaceDetectorOptions cascades_only = options;  // as before the HOG fallback and the padded search
  cascades_only.hog_fallback = false;
  cascades_only.padded_search_border = 0.0;
  FaceDetector with_hog(options), without_hog(cascades_only);
  with_hog.detect(cv::Mat(100, 100, CV_8U, cv::Scalar(0)));  // unpacks the HOG detector (0.26 s) untimed
  int found_without = 0, found_with = 0, by_hog = 0, by_rotated = 0, by_padded = 0;
  double ms_without = 0, ms_with = 0, ms_hog_images = 0, ms_hog_images_before = 0;
  int hog_images = 0;
  for (const LabelledImage& item : dataset.items) {
    std::clock_t start = std::clock();
    const auto old = without_hog.detect(item.image);
    const double ms_old = processor_ms(start);
    ms_without += ms_old;
    start = std::clock();
    const auto now = with_hog.detect(item.image);
    const double ms = processor_ms(start);
    ms_with += ms;
    found_without += match_detection(old, item.shape) >= 0;
    const int k = match_detection(now, item.shape);
    if (k >= 0) {
      ++found_with;
      by_hog += now[k].source == FaceDetection::Source::Hog;
      by_rotated += now[k].rotation != 0.0;
      by_padded += now[k].source == FaceDetection::Source::Padded;
    } else {
      std::printf("  not found: %s\n", item.name.c_str());
    }
    const bool upright_found = std::any_of(now.begin(), now.end(), [](const FaceDetection& d) {
      return d.source == FaceDetection::Source::Cascade && d.rotation == 0.0;
    });
    if (!upright_found) {
      ms_hog_images += ms;
      ms_hog_images_before += ms_old;
      ++hog_images;
    }
  }
  const double n = static_cast<double>(dataset.items.size());
  std::printf("%zu images\n", dataset.items.size());
  std::printf("cascades only:        %4d found, %6.1f ms per image\n", found_without, ms_without / n);
  std::printf(
      "with the fallbacks:   %4d found (%d by HOG, %d by the rotated search, %d by the padded search), %6.1f ms per "
      "image\n",
      found_with, by_hog, by_rotated, by_padded, ms_with / n);
  std::printf("on the %d images the upright cascades miss: %.1f ms per image, %.1f ms with the cascades only\n",
              hog_images, ms_hog_images / std::max(1, hog_images), ms_hog_images_before / std::max(1, hog_images));
}

// The frontal cascade's box against dlib's HOG box, on the faces both find (the HOG detector's
// time per image includes its unpacking once, 0.26 s).
void calibrate(const Dataset& dataset) {
  FaceDetectorOptions frontal_only;
  frontal_only.profile_cascade.clear();
  frontal_only.rotated_search_degrees = 0.0;
  frontal_only.hog_fallback = false;
  FaceDetector cascade(frontal_only);
  HogFaceDetector hog;
  std::vector<double> scale, dx, dy;
  int hog_found = 0, hog_ms_count = 0;
  double hog_ms = 0;
  for (const LabelledImage& item : dataset.items) {
    const cv::Mat& gray = item.image;
    const double shrink =
        std::min(1.0, frontal_only.max_image_side / static_cast<double>(std::max(gray.cols, gray.rows)));
    cv::Mat small = gray;
    if (shrink < 1.0) cv::resize(gray, small, cv::Size(), shrink, shrink, cv::INTER_AREA);
    const std::clock_t start = std::clock();
    std::vector<FaceDetection> hog_boxes;
    for (const HogFace& face : hog.detect(small, 0)) {
      FaceDetection d;
      d.box = cv::Rect2d(face.box.x / shrink, face.box.y / shrink, face.box.width / shrink, face.box.height / shrink);
      hog_boxes.push_back(d);
    }
    hog_ms += processor_ms(start);
    ++hog_ms_count;
    const int h = match_detection(hog_boxes, item.shape);
    if (h < 0) continue;
    ++hog_found;
    const auto cascade_boxes = cascade.detect(gray);
    const int c = match_detection(cascade_boxes, item.shape);
    if (c < 0) continue;
    const cv::Rect2d& a = cascade_boxes[c].box;
    const cv::Rect2d& b = hog_boxes[h].box;
    scale.push_back(a.width / b.width);
    dx.push_back((a.x + 0.5 * a.width - b.x - 0.5 * b.width) / b.width);
    dy.push_back((a.y + 0.5 * a.height - b.y - 0.5 * b.height) / b.width);
  }
  const Summary s = summarise(scale), x = summarise(dx), y = summarise(dy);
  std::printf("HOG (no enlarging) found %d of %zu faces, %.1f ms per image; both found %zu\n", hog_found,
              dataset.items.size(), hog_ms / std::max(1, hog_ms_count), scale.size());
  std::printf(
      "cascade box / HOG box: scale mean %.4f median %.4f sd %.4f; centre offset in HOG widths: "
      "x mean %+.4f median %+.4f sd %.4f, y mean %+.4f median %+.4f sd %.4f\n",
      s.mean, s.median, s.sd, x.mean, x.median, x.sd, y.mean, y.median, y.sd);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The face detector's stages on labelled images: faces found, time, the HOG box's calibration"};
  std::filesystem::path data = apps::shared_data_root(), list = "data/300w-train-dev.txt";
  bool calibration = false;
  FaceDetectorOptions options;
  app.add_option("--data", data, "The shared data root ($FACETRACK_DATA, else ../shared)")->capture_default_str();
  app.add_option("--list", list, "Image list, relative to --data")->capture_default_str();
  app.add_option("--hog-upsample-max-side", options.hog_upsample_max_side,
                 "The HOG fallback enlarges images whose longer side (shrunk) is at most this")
      ->capture_default_str();
  app.add_flag("--calibrate", calibration, "Also measure the frontal cascade's box against the HOG box");
  CLI11_PARSE(app, argc, argv);
  try {
    const Dataset dataset = load_dataset(DatasetOptions{data / "data" / "300w-train", data / list});
    options.validate();
    stages(dataset, options);
    if (calibration) calibrate(dataset);
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_detector: %s\n", e.what());
    return 1;
  }
  return 0;
}
