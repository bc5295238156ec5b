#pragma once
// ft-eval's model: each row of a results CSV matched to its true landmarks and measured, and
// the statistics of a set of such rows.

#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "facetrack/core/evaluation.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/results_csv.hpp"

namespace facetrack::eval {

// The regions reported, in this order: the markup's regions with both lips taken together (a
// reader asks "how good are the lips", rarely "the inner lips").
constexpr std::array<ibug68::Region, 5> kReportRegions{
    {{"jaw", 0, 17}, {"brows", 17, 27}, {"nose", 27, 36}, {"eyes", 36, 48}, {"lips", 48, 68}}};
using RegionErrors = std::array<double, kReportRegions.size()>;

// One CSV row measured against its truth.
struct ImageEvaluation {
  std::string file;           // as written in the CSV
  std::string stem;           // the key that matches it to STEM.pts
  std::optional<double> nme;  // nullopt: the tool found no face
  RegionErrors region_nme{};  // only when found
  double rmse_px = 0.0;       // only when found
  double iod_px = 0.0;        // the truth's inter-ocular distance
};

struct CsvEvaluation {
  std::filesystem::path csv;
  std::vector<ImageEvaluation> images;
  std::vector<std::string> skipped;  // rows without truth, left out by --skip-missing
};

// The true shapes in a folder of STEM.pts files, each read once however many CSVs ask for it.
class TruthFolder {
 public:
  explicit TruthFolder(std::filesystem::path folder);  // throws Error if it is not a folder
  std::filesystem::path pts_path(const std::string& stem) const { return folder_ / (stem + ".pts"); }
  // The shape of STEM.pts, or nullptr when there is no such file; throws Error for a bad file.
  const Shape2D* find(const std::string& stem);

 private:
  std::filesystem::path folder_;
  std::map<std::string, std::optional<Shape2D>> cache_;
};

// One result measured against its truth (STEM.pts read as `truth`).
ImageEvaluation measure_result(const ImageResult& result, const std::string& stem, const Shape2D& truth);

// Reads and measures one CSV. A row whose truth is missing is an Error naming the CSV and the
// row's file, unless skip_missing; two rows for one stem are always an Error.
CsvEvaluation evaluate_csv(const std::filesystem::path& csv, TruthFolder& truth, bool skip_missing);

struct Statistics {
  ErrorSummary summary;
  RegionErrors region_mean{};  // mean region NME over the found images (NaN: none found)
  double rmse_mean_px = 0.0;   // over the found images
  double iod_mean_px = 0.0;    // mean face size of the found images
};

Statistics statistics(const std::vector<ImageEvaluation>& images, double threshold);

ImageErrors errors_of(const std::vector<ImageEvaluation>& images);

// The stems that every evaluation found a face in: the fair ground for comparing accuracy.
std::set<std::string> found_by_all(const std::vector<CsvEvaluation>& evaluations);

std::vector<ImageEvaluation> restricted_to(const std::vector<ImageEvaluation>& images,
                                           const std::set<std::string>& stems);

}  // namespace facetrack::eval
