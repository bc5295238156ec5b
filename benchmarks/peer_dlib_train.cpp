// peer_dlib_train: dlib's regression-tree shape predictor (Kazemi & Sullivan 2014) trained by
// dlib's own trainer on a labelled list of ours, so that facetrack can be compared with dlib's
// method on the same training photos. dlib's shipped model was trained on all of 300-W's training
// images (LFPW, HELEN, AFW and iBUG, about 3,300 photos, the dev split among them); a model
// trained here on the fit split has seen neither more photos than facetrack's nor the dev split.
//
//   build/bin/peer_dlib_train --data ../shared/data/300w-train --list ../shared/data/300w-train-fit.txt
//       --out dlib-fit.dat
//   build/bin/peer_dlib --images ../shared/data/300w-train-dev.txt --data-dir ../shared/data/300w-train
//       --model dlib-fit.dat --csv dlib-fit-dev.csv
//
// Each face is boxed as dlib boxes it when it predicts: by the HOG detector (the detection that
// overlaps the truth's bounding box best), so the trained model and peer_dlib's detections agree.
// Faces the detector misses are left out. Each face is used as it is and mirrored (the trainer
// does not mirror), the mirrored points moved by twice the labels' x offset as ft-train moves
// them (Mirroring, measured on the list unless given; dlib's points are whole pixels, so the
// move is rounded). The trainer's options are dlib's defaults unless given.

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv.h>
#include <omp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "dlib_peer.hpp"
#include "facetrack/core/dataset.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/label_offset.hpp"
#include "facetrack/core/landmarks.hpp"

namespace fs = std::filesystem;
using namespace facetrack;

namespace {

struct Options {
  fs::path data;
  fs::path list;
  fs::path out;
  int upsample = 1;
  bool mirror = true;
  std::optional<double> label_x_offset;  // empty: measured on the list
  // dlib::shape_predictor_trainer's defaults.
  int oversampling = 20;
  int cascade_depth = 10;
  int trees_per_level = 500;
  int tree_depth = 4;
  double nu = 0.1;
  int feature_pool_size = 400;
  int threads = 2;
};

// One training face: a crop of its photo around the box (grey), with the box and the truth in it.
struct TrainingFace {
  dlib::array2d<unsigned char> crop;
  dlib::full_object_detection parts;
};

double overlap(const dlib::rectangle& a, const dlib::rectangle& b) {
  const double inter = a.intersect(b).area();
  return inter / double(a.area() + b.area() - inter);
}

dlib::rectangle bounding_box(const Shape2D& shape) {
  const Eigen::Vector2d lo = shape.colwise().minCoeff(), hi = shape.colwise().maxCoeff();
  return dlib::rectangle(std::lround(lo.x()), std::lround(lo.y()), std::lround(hi.x()), std::lround(hi.y()));
}

// The detection that overlaps the truth's box best (by at least a quarter), else none.
std::optional<dlib::rectangle> matching_detection(const std::vector<peer::Detection>& detections,
                                                  const Shape2D& truth) {
  const dlib::rectangle truth_box = bounding_box(truth);
  std::optional<dlib::rectangle> best;
  double best_overlap = 0.25;
  for (const peer::Detection& d : detections)
    if (overlap(d.box, truth_box) > best_overlap) {
      best_overlap = overlap(d.box, truth_box);
      best = d.box;
    }
  return best;
}

// The face cut out with a margin of its box's size on each side (the trees sample only inside
// the box and a little around it), as dlib's training data: whole pixels, the truth rounded.
TrainingFace training_face(const cv::Mat& grey, const dlib::rectangle& box, const Shape2D& truth) {
  const cv::Rect wanted(int(box.left() - box.width()), int(box.top() - box.height()), int(3 * box.width()),
                        int(3 * box.height()));
  const cv::Rect region = wanted & cv::Rect(0, 0, grey.cols, grey.rows);
  TrainingFace face;
  dlib::assign_image(face.crop, dlib::cv_image<unsigned char>(grey(region).clone()));
  std::vector<dlib::point> points;
  for (int i = 0; i < truth.rows(); ++i)
    points.emplace_back(std::lround(truth(i, 0) - region.x), std::lround(truth(i, 1) - region.y));
  face.parts = dlib::full_object_detection(dlib::translate_rect(box, -region.x, -region.y), points);
  return face;
}

// The face flipped left to right, its points `shift` pixels right of the plain flip's.
TrainingFace mirrored(const TrainingFace& face, long shift) {
  TrainingFace flipped;
  dlib::flip_image_left_right(face.crop, flipped.crop);
  const long w = face.crop.nc();
  const auto& index = ibug68::mirror_index();
  std::vector<dlib::point> points(face.parts.num_parts());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const dlib::point& p = face.parts.part(index[i]);
    points[i] = dlib::point(w - 1 - p.x() + shift, p.y());
  }
  const dlib::rectangle& r = face.parts.get_rect();
  flipped.parts =
      dlib::full_object_detection(dlib::rectangle(w - 1 - r.right(), r.top(), w - 1 - r.left(), r.bottom()), points);
  return flipped;
}

// The list's faces that the detector finds, boxed by it (in parallel: a detector per thread).
std::vector<TrainingFace> detected_faces(const Dataset& dataset, int upsample, int& missed) {
  std::vector<std::optional<TrainingFace>> faces(dataset.items.size());
#pragma omp parallel
  {
    dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
#pragma omp for schedule(dynamic)
    for (std::size_t i = 0; i < dataset.items.size(); ++i) {
      const LabelledImage& item = dataset.items[i];
      const cv::Mat bgr = cv::imread(item.image_path.string(), cv::IMREAD_COLOR);
      if (bgr.empty()) continue;  // load_dataset has checked every image; unreachable but harmless
      const auto box = matching_detection(peer::detect_faces(detector, peer::to_rgb(bgr), upsample), item.shape);
      if (box) faces[i] = training_face(item.image, *box, item.shape);
    }
  }
  std::vector<TrainingFace> found;
  missed = 0;
  for (auto& face : faces) {
    if (face)
      found.push_back(std::move(*face));
    else
      ++missed;
  }
  return found;
}

void validate(const Options& o) {
  if (o.upsample < 0 || o.upsample > 3) throw Error("--upsample: must be 0 to 3");
  if (o.oversampling < 1) throw Error("--oversampling: must be at least 1");
  if (o.cascade_depth < 1 || o.trees_per_level < 1 || o.tree_depth < 1 || o.tree_depth > 10)
    throw Error("--cascade-depth, --trees-per-level: at least 1; --tree-depth: 1 to 10");
  if (!(o.nu > 0 && o.nu <= 1)) throw Error("--nu: must be in (0, 1]");
  if (o.feature_pool_size < 2) throw Error("--feature-pool-size: must be at least 2");
  if (o.threads < 1) throw Error("--threads: must be at least 1");
  if (o.out.empty()) throw Error("--out: required");
}

int run(const Options& options) {
  validate(options);
  DatasetOptions dataset_options;
  dataset_options.directory = options.data;
  dataset_options.list_file = options.list;
  const Dataset dataset = load_dataset(dataset_options);
  omp_set_num_threads(options.threads);

  double label_x_offset = options.label_x_offset.value_or(0.0);
  if (options.mirror && !options.label_x_offset) {
    const LabelOffsetEstimate measured = measure_label_x_offset(dataset.items);
    if (measured.measured())
      label_x_offset = measured.x_offset;
    else
      std::fprintf(stderr, "peer_dlib_train: warning: %s: too few faces to measure the labels' x offset on; mirrored "
                   "at 0 (--label-x-offset gives it)\n", options.list.string().c_str());
  }
  const long shift = std::lround(2.0 * label_x_offset);
  if (options.mirror)
    std::fprintf(stderr, "peer_dlib_train: the labels %.2f px right of their content: mirrored points moved %ld px\n",
                 label_x_offset, shift);

  int missed = 0;
  std::vector<TrainingFace> faces = detected_faces(dataset, options.upsample, missed);
  std::fprintf(stderr, "peer_dlib_train: %zu faces boxed by the HOG detector, %d missed (left out)\n", faces.size(),
               missed);
  if (faces.size() < 2) throw Error(options.list.string() + ": fewer than 2 faces found to train on");

  dlib::array<dlib::array2d<unsigned char>> images;
  std::vector<std::vector<dlib::full_object_detection>> parts;
  for (TrainingFace& face : faces) {
    if (options.mirror) {
      TrainingFace flipped = mirrored(face, shift);
      images.push_back(std::move(flipped.crop));
      parts.push_back({flipped.parts});
    }
    images.push_back(std::move(face.crop));
    parts.push_back({face.parts});
  }

  dlib::shape_predictor_trainer trainer;
  trainer.set_oversampling_amount(options.oversampling);
  trainer.set_cascade_depth(options.cascade_depth);
  trainer.set_num_trees_per_cascade_level(options.trees_per_level);
  trainer.set_tree_depth(options.tree_depth);
  trainer.set_nu(options.nu);
  trainer.set_feature_pool_size(options.feature_pool_size);
  trainer.set_num_threads(options.threads);
  trainer.be_verbose();
  const dlib::shape_predictor predictor = trainer.train(images, parts);

  const fs::path partial = options.out.string() + ".partial";
  dlib::serialize(partial.string()) << predictor;
  fs::rename(partial, options.out);
  std::printf("peer_dlib_train: %zu training images (%s), model written to %s\n", images.size(),
              options.mirror ? "with their mirrors" : "not mirrored", options.out.string().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"peer_dlib_train: dlib's shape predictor trained by dlib's trainer on a labelled list"};
  Options o;
  app.add_option("--data", o.data, "Folder of the labelled images (NAME.jpg beside NAME.pts)")->required();
  app.add_option("--list", o.list, "List file of the names to train on")->required();
  app.add_option("--out", o.out, "dlib model file to write")->required();
  app.add_option("--upsample", o.upsample, "Times the image is doubled before detection")->capture_default_str();
  app.add_flag("!--no-mirror", o.mirror, "Do not add the mirrored faces");
  app.add_option_function<double>(
         "--label-x-offset", [&o](double pixels) { o.label_x_offset = pixels; },
         "Pixels right of their content the images are labelled, for the mirrored faces (default: measured on "
         "the list, as ft-train does)")
      ->type_name("PX");
  app.add_option("--oversampling", o.oversampling, "Starts per face (dlib's oversampling_amount)")
      ->capture_default_str();
  app.add_option("--cascade-depth", o.cascade_depth, "Levels of the cascade")->capture_default_str();
  app.add_option("--trees-per-level", o.trees_per_level, "Trees per level")->capture_default_str();
  app.add_option("--tree-depth", o.tree_depth, "Depth of each tree")->capture_default_str();
  app.add_option("--nu", o.nu, "Shrinkage of the leaves")->capture_default_str();
  app.add_option("--feature-pool-size", o.feature_pool_size, "Pixels sampled per level")->capture_default_str();
  app.add_option("--threads", o.threads, "Threads for detection and training")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peer_dlib_train: error: %s\n", e.what());
    return 1;
  }
}
