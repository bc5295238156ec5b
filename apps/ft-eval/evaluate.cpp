#include "evaluate.hpp"

#include <limits>

#include "facetrack/core/error.hpp"
#include "facetrack/core/results_csv.hpp"

namespace fs = std::filesystem;

namespace facetrack::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

ImageEvaluation measure_result(const ImageResult& result, const std::string& stem, const Shape2D& truth) {
  ImageEvaluation image;
  image.file = result.file;
  image.stem = stem;
  image.iod_px = ibug68::inter_ocular_distance(truth);
  if (!result.success) return image;
  image.nme = inter_ocular_nme(result.shape, truth);
  for (std::size_t r = 0; r < kReportRegions.size(); ++r)
    image.region_nme[r] = region_nme(result.shape, truth, kReportRegions[r]);
  image.rmse_px = rmse_pixels(result.shape, truth);
  return image;
}

namespace {

// The mean of value(image) over the images with a face found (NaN if none).
template <typename Value>
double mean_over_found(const std::vector<ImageEvaluation>& images, Value value) {
  double sum = 0;
  int found = 0;
  for (const auto& image : images) {
    if (!image.nme) continue;
    sum += value(image);
    ++found;
  }
  return found > 0 ? sum / found : kNaN;
}

}  // namespace

TruthFolder::TruthFolder(fs::path folder) : folder_(std::move(folder)) {
  std::error_code ec;
  if (!fs::is_directory(folder_, ec)) throw Error(folder_.string() + ": truth folder not found");
}

const Shape2D* TruthFolder::find(const std::string& stem) {
  auto entry = cache_.find(stem);
  if (entry == cache_.end()) {
    const fs::path path = pts_path(stem);
    std::error_code ec;
    std::optional<Shape2D> shape;
    if (fs::is_regular_file(path, ec)) {
      shape = read_pts(path);  // refuses coinciding outer eye corners (the error's scale)
    }
    entry = cache_.emplace(stem, std::move(shape)).first;
  }
  return entry->second ? &*entry->second : nullptr;
}

CsvEvaluation evaluate_csv(const fs::path& csv, TruthFolder& truth, bool skip_missing) {
  CsvEvaluation evaluation{csv, {}, {}};
  std::map<std::string, std::string> file_of_stem;  // to catch two rows for one image
  const std::vector<ImageResult> results = read_image_results_csv(csv);
  if (results.empty()) throw Error(csv.string() + ": no result rows (only the header)");
  for (const ImageResult& result : results) {
    const std::string stem = fs::path(result.file).stem().string();
    const auto [previous, added] = file_of_stem.emplace(stem, result.file);
    if (!added)
      throw Error(csv.string() + ": two rows for the image '" + stem + "' ('" + previous->second + "' and '" +
                  result.file + "')");
    const Shape2D* shape = truth.find(stem);
    if (shape) {
      evaluation.images.push_back(measure_result(result, stem, *shape));
    } else if (skip_missing) {
      evaluation.skipped.push_back(result.file);
    } else {
      throw Error(csv.string() + ": no truth for the row '" + result.file + "': " + truth.pts_path(stem).string() +
                  " not found (--skip-missing leaves such rows out)");
    }
  }
  if (evaluation.images.empty()) throw Error(csv.string() + ": no row has a truth file");
  return evaluation;
}

ImageErrors errors_of(const std::vector<ImageEvaluation>& images) {
  ImageErrors errors;
  errors.reserve(images.size());
  for (const auto& image : images) errors.push_back(image.nme);
  return errors;
}

Statistics statistics(const std::vector<ImageEvaluation>& images, double threshold) {
  Statistics s;
  s.summary = summarise_errors(errors_of(images), threshold);
  s.rmse_mean_px = mean_over_found(images, [](const ImageEvaluation& i) { return i.rmse_px; });
  s.iod_mean_px = mean_over_found(images, [](const ImageEvaluation& i) { return i.iod_px; });
  for (std::size_t r = 0; r < kReportRegions.size(); ++r)
    s.region_mean[r] = mean_over_found(images, [r](const ImageEvaluation& i) { return i.region_nme[r]; });
  return s;
}

std::set<std::string> found_by_all(const std::vector<CsvEvaluation>& evaluations) {
  std::map<std::string, std::size_t> found_count;
  for (const auto& evaluation : evaluations)
    for (const auto& image : evaluation.images)
      if (image.nme) ++found_count[image.stem];
  std::set<std::string> common;
  for (const auto& [stem, count] : found_count)
    if (count == evaluations.size()) common.insert(stem);
  return common;
}

std::vector<ImageEvaluation> restricted_to(const std::vector<ImageEvaluation>& images,
                                           const std::set<std::string>& stems) {
  std::vector<ImageEvaluation> kept;
  for (const auto& image : images)
    if (stems.count(image.stem)) kept.push_back(image);
  return kept;
}

}  // namespace facetrack::eval
