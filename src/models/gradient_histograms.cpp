#include "gradient_histograms.hpp"

#include <cmath>
#include <vector>

#include "facetrack/core/check.hpp"

namespace facetrack::detail {

namespace {
constexpr double kPi = 3.14159265358979323846;
// The normalisation's floor, against the noise of a flat neighbourhood (histogram units: the
// texture is normalised to unit variance, so a strong edge has gradients of about 1).
constexpr double kEnergyFloor = 0.01;

int cells_along(int pixels, int cell_size) {
  return (pixels + cell_size - 1) / cell_size;
}
}  // namespace

int gradient_histogram_size(const TextureModel& frame, int cell_size, int orientation_bins) {
  const cv::Size size = frame.warp().frame_size();
  return cells_along(size.width, cell_size) * cells_along(size.height, cell_size) * orientation_bins;
}

Eigen::VectorXd gradient_histograms(const TextureModel& frame, const Eigen::VectorXd& texture, int cell_size,
                                    int orientation_bins) {
  FACETRACK_CHECK(texture.size() == frame.num_pixels());
  FACETRACK_CHECK(cell_size > 0 && orientation_bins > 0);
  const cv::Size size = frame.warp().frame_size();
  const int width = size.width, height = size.height;
  // The texture back in its frame, with the mask beside it.
  std::vector<double> value(static_cast<std::size_t>(width) * height, 0.0);
  std::vector<char> inside(value.size(), 0);
  const auto& pixels = frame.warp().pixels();
  const auto& mask = frame.mask_pixels();
  for (std::size_t k = 0; k < mask.size(); ++k) {
    const auto& p = pixels[static_cast<std::size_t>(mask[k])];
    const std::size_t at = static_cast<std::size_t>(p.y) * width + p.x;
    value[at] = texture(static_cast<Eigen::Index>(k));
    inside[at] = 1;
  }

  const int cells_x = cells_along(width, cell_size), cells_y = cells_along(height, cell_size);
  const int bins = orientation_bins;
  std::vector<double> histogram(static_cast<std::size_t>(cells_x) * cells_y * bins, 0.0);
  for (int y = 1; y + 1 < height; ++y) {
    for (int x = 1; x + 1 < width; ++x) {
      const std::size_t at = static_cast<std::size_t>(y) * width + x;
      if (!inside[at] || !inside[at - 1] || !inside[at + 1] || !inside[at - width] || !inside[at + width]) continue;
      const double gx = value[at + 1] - value[at - 1];
      const double gy = value[at + width] - value[at - width];
      const double magnitude = std::sqrt(gx * gx + gy * gy);
      if (magnitude == 0.0) continue;
      double angle = std::atan2(gy, gx);  // unsigned: a dark-to-light edge and its reverse agree
      if (angle < 0.0) angle += kPi;
      // Bin centres at (b + 0.5) * pi / bins; the magnitude is shared by the two nearest.
      const double position = angle / kPi * bins - 0.5;
      const int lower = static_cast<int>(std::floor(position));
      const double upper_share = position - lower;
      double* cell = &histogram[(static_cast<std::size_t>(y / cell_size) * cells_x + x / cell_size) * bins];
      cell[(lower + bins) % bins] += (1.0 - upper_share) * magnitude;
      cell[(lower + 1) % bins] += upper_share * magnitude;
    }
  }

  std::vector<double> energy(static_cast<std::size_t>(cells_x) * cells_y, 0.0);
  for (std::size_t c = 0; c < energy.size(); ++c)
    for (int b = 0; b < bins; ++b) energy[c] += histogram[c * bins + b] * histogram[c * bins + b];
  Eigen::VectorXd out(static_cast<Eigen::Index>(histogram.size()));
  for (int cy = 0; cy < cells_y; ++cy) {
    for (int cx = 0; cx < cells_x; ++cx) {
      double around = 0.0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = cx + dx, ny = cy + dy;
          if (nx >= 0 && ny >= 0 && nx < cells_x && ny < cells_y)
            around += energy[static_cast<std::size_t>(ny) * cells_x + nx];
        }
      const double norm = std::sqrt(around / 9.0 + kEnergyFloor);
      const std::size_t c = static_cast<std::size_t>(cy) * cells_x + cx;
      for (int b = 0; b < bins; ++b) out(static_cast<Eigen::Index>(c * bins + b)) = histogram[c * bins + b] / norm;
    }
  }
  return out;
}

}  // namespace facetrack::detail
