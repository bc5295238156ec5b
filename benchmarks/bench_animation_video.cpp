// Animation on a real video: does the retargeted expression follow the tracked face? Reads the
// CSV of `ft-track --avatar` (landmarks and blendshape coefficients per frame) and prints
// - the Pearson correlation of jawOpen with the inner-lip opening |p62 - p66| / inter-ocular;
// - per eye, the correlation of eyeBlinkLeft/Right with the eyelid opening (mean of the two
//   upper-lower lid distances / inter-ocular; negative: closing the eye raises the blink), and
//   the blinks: runs of frames where the lid opening drops below 60% of its median, and in how
//   many of them the shape rises above its 95th percentile over the frames away from any dip.
// - four figures of spurious activity (a face on a webcam rarely needs any of these):
//   rare:  the mean of cheekPuff, jawForward, mouthShrugLower, noseSneerLeft and noseSneerRight;
//   clash: the mean of min(eyeWide, eyeSquint), for each eye (opposite shapes at once);
//   asym:  the mean of |browDownLeft - browDownRight| and |browOuterUpLeft - browOuterUpRight|;
//   busy:  the number of shapes above 0.3 in the average frame.
// ARKit's "Left" is the subject's left eye: iBUG points 42-47 in an unmirrored video.
//
//   build/bin/ft-track --video ../shared/video/talking-face.mp4 --avatar \
//       ../shared/avatars/ict-face/ict-face.glb --csv anim.csv
//   build/bin/bench_animation_video --csv anim.csv

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/tracking_csv.hpp"

using namespace facetrack;

namespace {

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) ma += a[i] / n, mb += b[i] / n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

double distance(const Shape2D& s, int i, int j) {
  return (s.row(i) - s.row(j)).norm();
}

// Runs [begin, end) of frames where `flag` holds.
std::vector<std::pair<std::size_t, std::size_t>> runs(const std::vector<bool>& flag) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t i = 0; i < flag.size(); ++i) {
    if (!flag[i]) continue;
    std::size_t j = i;
    while (j < flag.size() && flag[j]) ++j;
    out.emplace_back(i, j);
    i = j;
  }
  return out;
}

// The spurious-activity figures (see the top of the file) over the retargeted frames.
struct SpuriousActivity {
  double rare = 0, clash = 0, asym = 0;
  int busy = 0;
};

int column(const TrackingCsv& csv, const std::string& name);

SpuriousActivity spurious_activity(const TrackingCsv& csv) {
  const std::vector<std::string> rare_names = {"cheekPuff", "jawForward", "mouthShrugLower", "noseSneerLeft",
                                               "noseSneerRight"};
  std::vector<int> rare;
  for (const auto& n : rare_names) rare.push_back(column(csv, n));
  const int wide[2] = {column(csv, "eyeWideLeft"), column(csv, "eyeWideRight")};
  const int squint[2] = {column(csv, "eyeSquintLeft"), column(csv, "eyeSquintRight")};
  const int brow_down[2] = {column(csv, "browDownLeft"), column(csv, "browDownRight")};
  const int brow_up[2] = {column(csv, "browOuterUpLeft"), column(csv, "browOuterUpRight")};
  SpuriousActivity s;
  std::vector<double> mean(csv.coefficient_names.size(), 0.0);
  int frames = 0;
  for (const auto& f : csv.frames) {
    if (!f.success || f.coefficients.empty() || !std::isfinite(f.coefficients[0])) continue;
    const auto& c = f.coefficients;
    auto at = [&](int j) { return c[static_cast<std::size_t>(j)]; };
    double r = 0;
    for (int j : rare) r += at(j) / static_cast<double>(rare.size());
    s.rare += r;
    s.clash += 0.5 * (std::min(at(wide[0]), at(squint[0])) + std::min(at(wide[1]), at(squint[1])));
    s.asym += 0.5 * (std::abs(at(brow_down[0]) - at(brow_down[1])) + std::abs(at(brow_up[0]) - at(brow_up[1])));
    for (std::size_t j = 0; j < mean.size(); ++j) mean[j] += c[j];
    ++frames;
  }
  if (frames == 0) return s;
  s.rare /= frames;
  s.clash /= frames;
  s.asym /= frames;
  for (double m : mean) s.busy += m / frames > 0.3;
  return s;
}

int column(const TrackingCsv& csv, const std::string& name) {
  const auto it = std::find(csv.coefficient_names.begin(), csv.coefficient_names.end(), name);
  if (it == csv.coefficient_names.end()) throw Error("the CSV has no " + name + " column (run ft-track --avatar)");
  return static_cast<int>(it - csv.coefficient_names.begin());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_animation_video: retargeted coefficients against the tracked landmarks of a real video"};
  std::filesystem::path csv_path;
  app.add_option("--csv", csv_path, "CSV of ft-track --avatar")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    const TrackingCsv csv = read_tracking_csv(csv_path);
    const int jaw = column(csv, "jawOpen");
    const int blink[2] = {column(csv, "eyeBlinkRight"), column(csv, "eyeBlinkLeft")};
    // iBUG eyes: 36-41 is the subject's right eye, 42-47 the left; lids 37/41, 38/40 (+6).
    std::vector<double> lips, jaw_open, lid[2], blink_value[2];
    for (const auto& f : csv.frames) {
      if (!f.success || f.coefficients.empty() || !std::isfinite(f.coefficients[0])) continue;
      const double iod = ibug68::inter_ocular_distance(f.shape);
      lips.push_back(distance(f.shape, 62, 66) / iod);
      jaw_open.push_back(f.coefficients[static_cast<std::size_t>(jaw)]);
      for (int eye = 0; eye < 2; ++eye) {
        const int o = 6 * eye;
        lid[eye].push_back(0.5 * (distance(f.shape, 37 + o, 41 + o) + distance(f.shape, 38 + o, 40 + o)) / iod);
        blink_value[eye].push_back(f.coefficients[static_cast<std::size_t>(blink[eye])]);
      }
    }
    if (lips.size() < 3) throw Error(csv_path.string() + ": fewer than 3 retargeted frames");
    std::printf("%zu retargeted frames of %zu\n", lips.size(), csv.frames.size());
    std::printf("jawOpen vs inner-lip opening: r = %.3f\n", pearson(jaw_open, lips));
    const char* names[2] = {"eyeBlinkRight (points 36-41)", "eyeBlinkLeft (points 42-47)"};
    for (int eye = 0; eye < 2; ++eye) {
      std::vector<double> sorted = lid[eye];
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
      const double median = sorted[sorted.size() / 2];
      std::vector<bool> closed;
      for (std::size_t i = 0; i < lid[eye].size(); ++i) closed.push_back(lid[eye][i] < 0.6 * median);
      // A blink "shows" when the shape's peak over the dip (and 2 frames either side) rises above
      // its 95th percentile over the frames away from every dip.
      const auto dips = runs(closed);
      std::vector<double> away;
      for (std::size_t i = 0; i < closed.size(); ++i) {
        bool near = false;
        for (std::size_t k = i >= 3 ? i - 3 : 0; k < std::min(closed.size(), i + 4); ++k) near = near || closed[k];
        if (!near) away.push_back(blink_value[eye][i]);
      }
      std::sort(away.begin(), away.end());
      const double p95 = away.empty() ? 0.0 : away[away.size() * 95 / 100];
      int shown = 0;
      double peak_sum = 0;
      for (const auto& [b, e] : dips) {
        const auto first = blink_value[eye].begin() + static_cast<long>(b >= 2 ? b - 2 : 0);
        const auto last = blink_value[eye].begin() + static_cast<long>(std::min(e + 2, blink_value[eye].size()));
        const double peak = *std::max_element(first, last);
        shown += peak > p95;
        peak_sum += peak;
      }
      std::printf(
          "%s vs lid opening: r = %.3f; %zu lid dips below 60%% of the median opening, the shape peaks above "
          "its 95th percentile elsewhere (%.3f) in %d of them (mean peak %.3f)\n",
          names[eye], pearson(blink_value[eye], lid[eye]), dips.size(), p95, shown,
          dips.empty() ? 0.0 : peak_sum / static_cast<double>(dips.size()));
    }
    const SpuriousActivity spurious = spurious_activity(csv);
    std::printf("spurious activity: rare %.3f  clash %.3f  asym %.3f  busy %d\n", spurious.rare, spurious.clash,
                spurious.asym, spurious.busy);
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_animation_video: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
