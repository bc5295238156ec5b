#pragma once
// ft-eval's text output: the statistics tables on stdout and the per-image CSV.

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "evaluate.hpp"

namespace facetrack::eval {

// Short names for the CSVs in tables and legends: the file names, or the paths as given when
// two CSVs share a file name.
std::vector<std::string> display_labels(const std::vector<std::filesystem::path>& csvs);

// One row per CSV: images, found, NME mean and median (%), failures (%), AUC, the region means
// (%), RMSE and face size (px); columns aligned, "-" for a figure that does not exist.
void print_statistics_table(std::FILE* out, const std::vector<std::string>& labels, const std::vector<Statistics>& rows,
                            double threshold);

// Every row of every CSV: csv,file,found,nme,<regions>,rmse_px,iod_px (NMEs as fractions of the
// inter-ocular distance; empty error fields where no face was found). Written atomically.
void write_per_image_csv(const std::filesystem::path& path, const std::vector<std::string>& labels,
                         const std::vector<CsvEvaluation>& evaluations);

// "8%" for 0.08: the threshold as the column headers and titles show it.
std::string percent_label(double fraction);

}  // namespace facetrack::eval
