#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "facetrack/core/output_file.hpp"
#include "facetrack/core/results_csv.hpp"

namespace fs = std::filesystem;

namespace facetrack::eval {

namespace {

using Table = std::vector<std::vector<std::string>>;

// printf-style formatting of one figure, "-" for NaN (e.g. the mean NME when nothing was found).
std::string figure(double value, const char* format, double scale = 1.0) {
  if (std::isnan(value)) return "-";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value * scale);
  return buffer;
}

// The first column left-aligned (names), the others right-aligned (numbers), two spaces apart.
void print_table(std::FILE* out, const Table& table) {
  std::vector<std::size_t> widths;
  for (const auto& row : table) {
    widths.resize(std::max(widths.size(), row.size()), 0);
    for (std::size_t c = 0; c < row.size(); ++c) widths[c] = std::max(widths[c], row[c].size());
  }
  for (const auto& row : table) {
    std::string line;
    for (std::size_t c = 0; c < row.size(); ++c) {
      const std::string padding(widths[c] - row[c].size(), ' ');
      line += c == 0 ? row[c] + padding : "  " + padding + row[c];
    }
    std::fprintf(out, "%s\n", line.c_str());
  }
}

std::vector<std::string> header_row(double threshold) {
  std::vector<std::string> header{
      "source", "images", "found", "mean%", "median%", "failed%", "AUC@" + percent_label(threshold)};
  for (const auto& region : kReportRegions) header.push_back(std::string(region.name) + "%");
  header.insert(header.end(), {"RMSE px", "IOD px"});
  return header;
}

std::vector<std::string> statistics_row(const std::string& label, const Statistics& s) {
  std::vector<std::string> row{label,
                               std::to_string(s.summary.images),
                               std::to_string(s.summary.found),
                               figure(s.summary.mean, "%.2f", 100),
                               figure(s.summary.median, "%.2f", 100),
                               figure(s.summary.failure_rate, "%.1f", 100),
                               figure(s.summary.auc, "%.4f")};
  for (double region : s.region_mean) row.push_back(figure(region, "%.2f", 100));
  row.push_back(figure(s.rmse_mean_px, "%.2f"));
  row.push_back(figure(s.iod_mean_px, "%.1f"));
  return row;
}

std::string per_image_header() {
  std::string header = "csv,file,found,nme";
  for (const auto& region : kReportRegions) header += std::string(",") + region.name;
  return header + ",rmse_px,iod_px";
}

std::string per_image_row(const std::string& label, const ImageEvaluation& image) {
  std::string row = csv_field(label) + "," + csv_field(image.file) + (image.nme ? ",1," : ",0,");
  if (image.nme) {
    row += figure(*image.nme, "%.6f");
    for (double region : image.region_nme) row += "," + figure(region, "%.6f");
    row += "," + figure(image.rmse_px, "%.4f");
  } else {
    row += std::string(kReportRegions.size() + 1, ',');
  }
  return row + "," + figure(image.iod_px, "%.4f");
}

}  // namespace

std::vector<std::string> display_labels(const std::vector<fs::path>& csvs) {
  std::map<std::string, int> uses;
  for (const auto& csv : csvs) ++uses[csv.filename().string()];
  std::vector<std::string> labels;
  for (const auto& csv : csvs) {
    const std::string name = csv.filename().string();
    labels.push_back(uses[name] > 1 ? csv.string() : csv.stem().string());
  }
  return labels;
}

void print_statistics_table(std::FILE* out, const std::vector<std::string>& labels, const std::vector<Statistics>& rows,
                            double threshold) {
  Table table{header_row(threshold)};
  for (std::size_t i = 0; i < rows.size(); ++i) table.push_back(statistics_row(labels[i], rows[i]));
  print_table(out, table);
}

void write_per_image_csv(const fs::path& path, const std::vector<std::string>& labels,
                         const std::vector<CsvEvaluation>& evaluations) {
  std::string text = per_image_header() + "\n";
  for (std::size_t i = 0; i < evaluations.size(); ++i)
    for (const auto& image : evaluations[i].images) text += per_image_row(labels[i], image) + "\n";
  write_file_atomically(path, text);
}

std::string percent_label(double fraction) {
  return figure(fraction, "%g%%", 100);
}

}  // namespace facetrack::eval
