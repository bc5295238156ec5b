#include <catch2/catch.hpp>
#include <cmath>

#include "facetrack/core/error.hpp"
#include "facetrack/core/evaluation.hpp"

using namespace facetrack;

namespace {

// A 68-point "face" whose outer eye corners (36, 45) are 50 px apart.
Shape2D face_with_iod_50() {
  Shape2D shape(ibug68::kNumPoints, 2);
  for (int i = 0; i < shape.rows(); ++i) shape.row(i) << 100.0 + i, 200.0 + 2 * (i % 7);
  shape.row(ibug68::kRightEyeOuter) << 100.0, 150.0;
  shape.row(ibug68::kLeftEyeOuter) << 150.0, 150.0;
  return shape;
}

Shape2D shifted(Shape2D shape, double dx, double dy, int first = 0, int last = ibug68::kNumPoints) {
  shape.middleRows(first, last - first).rowwise() += Eigen::RowVector2d(dx, dy);
  return shape;
}

const ibug68::Region& region_named(const std::string& name) {
  for (const auto& region : ibug68::kRegions)
    if (name == region.name) return region;
  FAIL("no region " << name);
  return ibug68::kRegions.back();
}

}  // namespace

TEST_CASE("inter-ocular NME: a 1 px shift of a face with IOD 50 is 2%") {
  const Shape2D truth = face_with_iod_50();
  CHECK(inter_ocular_nme(truth, truth) == 0.0);
  CHECK(inter_ocular_nme(shifted(truth, 1, 0), truth) == Approx(0.02));
  CHECK(inter_ocular_nme(shifted(truth, 0.6, -0.8), truth) == Approx(0.02));
  CHECK(inter_ocular_nme(shifted(truth, 3, 4), truth) == Approx(0.10));
}

TEST_CASE("the NME is normalised by the truth's eye corners, not the estimate's") {
  const Shape2D truth = face_with_iod_50();
  Shape2D estimate = truth;
  estimate.row(ibug68::kLeftEyeOuter).x() += 68.0;  // one point 68 px off: mean error 1 px
  CHECK(inter_ocular_nme(estimate, truth) == Approx(1.0 / 50.0));
}

TEST_CASE("region NME: only the moved region has an error, and the regions add up to the NME") {
  const Shape2D truth = face_with_iod_50();
  const Shape2D estimate = shifted(truth, 2, 0, 0, 17);  // the jaw moved by 2 px
  CHECK(region_nme(estimate, truth, region_named("jaw")) == Approx(2.0 / 50.0));
  CHECK(region_nme(estimate, truth, region_named("brows")) == 0.0);
  CHECK(region_nme(estimate, truth, region_named("all")) == Approx(inter_ocular_nme(estimate, truth)));
  CHECK(inter_ocular_nme(estimate, truth) == Approx(2.0 * 17 / 68 / 50));

  double weighted = 0;
  for (const auto& region : ibug68::kRegions)
    if (std::string(region.name) != "all")
      weighted += region_nme(estimate, truth, region) * (region.last - region.first) / ibug68::kNumPoints;
  CHECK(weighted == Approx(inter_ocular_nme(estimate, truth)));
}

TEST_CASE("RMSE in pixels weighs large misses more than the mean") {
  const Shape2D truth = face_with_iod_50();
  const Shape2D estimate = shifted(truth, 3, 0, 0, 34);  // half the points 3 px off
  CHECK(rmse_pixels(estimate, truth) == Approx(std::sqrt(4.5)));
  CHECK(inter_ocular_nme(estimate, truth) * 50 == Approx(1.5));
  CHECK(rmse_pixels(shifted(truth, 3, 4), truth) == Approx(5.0));
}

TEST_CASE("error measures refuse shapes they cannot compare") {
  const Shape2D truth = face_with_iod_50();
  CHECK_THROWS_AS(inter_ocular_nme(Shape2D::Zero(5, 2), truth), Error);
  CHECK_THROWS_AS(inter_ocular_nme(Shape2D::Zero(5, 2), Shape2D::Zero(5, 2)), Error);
  CHECK_THROWS_WITH(inter_ocular_nme(truth, Shape2D::Zero(68, 2)), Catch::Contains("coincide"));
  CHECK_THROWS_AS(rmse_pixels(Shape2D::Zero(3, 2), Shape2D::Zero(4, 2)), Error);
  CHECK_THROWS_AS(region_nme(truth, truth, ibug68::Region{"bad", 60, 70}), Error);
}

TEST_CASE("error summary of a known set") {
  const ImageErrors errors{0.01, 0.02, 0.03, std::nullopt, 0.10};
  const ErrorSummary s = summarise_errors(errors);
  CHECK(s.images == 5);
  CHECK(s.found == 4);
  CHECK(s.mean == Approx(0.04));
  CHECK(s.median == Approx(0.025));
  CHECK(s.failure_rate == Approx(0.4));  // the miss and the 10% error
  // (0.07 + 0.06 + 0.05) / 0.08 / 5 images
  CHECK(s.auc == Approx(0.45));
  CHECK(summarise_errors({0.03, 0.01, 0.02}).median == Approx(0.02));
}

TEST_CASE("AUC is 1 for perfect results and 0 when everything failed") {
  CHECK(summarise_errors({0.0, 0.0, 0.0}).auc == 1.0);
  CHECK(summarise_errors({0.0, 0.0, 0.0}).failure_rate == 0.0);

  const ErrorSummary none = summarise_errors({std::nullopt, std::nullopt});
  CHECK(none.auc == 0.0);
  CHECK(none.failure_rate == 1.0);
  CHECK(none.found == 0);
  CHECK(std::isnan(none.mean));
  CHECK(std::isnan(none.median));

  const ErrorSummary far = summarise_errors({0.2, 0.08001});
  CHECK(far.auc == 0.0);
  CHECK(far.failure_rate == 1.0);
  CHECK(summarise_errors({0.08}).failure_rate == 0.0);  // "above the threshold" fails, not "at"
}

TEST_CASE("the threshold sets both the failures and the AUC's range") {
  const ErrorSummary s = summarise_errors({0.05, 0.15}, 0.10);
  CHECK(s.failure_rate == Approx(0.5));
  CHECK(s.auc == Approx(0.25));
  CHECK_THROWS_AS(summarise_errors({0.01}, 0.0), Error);
  const ErrorSummary empty = summarise_errors({});
  CHECK(empty.images == 0);
  CHECK(std::isnan(empty.auc));
}

TEST_CASE("cumulative error curve counts misses in the denominator only") {
  const ImageErrors errors{0.005, 0.015, std::nullopt, 0.5};
  const auto curve = cumulative_error_curve(errors, 0.02, 2);
  REQUIRE(curve.size() == 3);
  CHECK(curve[0].error == 0.0);
  CHECK(curve[0].fraction == 0.0);
  CHECK(curve[1].error == Approx(0.01));
  CHECK(curve[1].fraction == 0.25);
  CHECK(curve[2].error == Approx(0.02));
  CHECK(curve[2].fraction == 0.5);
  CHECK_THROWS_AS(cumulative_error_curve(errors, 0.0), Error);
  CHECK_THROWS_AS(cumulative_error_curve(errors, 0.08, 0), Error);
}

TEST_CASE("the exact AUC agrees with the area under a finely sampled curve") {
  ImageErrors errors;
  for (int i = 0; i < 50; ++i) errors.push_back(0.002 * i);  // 0 ... 0.098
  errors.push_back(std::nullopt);
  const auto curve = cumulative_error_curve(errors, 0.08, 8000);
  double area = 0;
  for (std::size_t k = 1; k < curve.size(); ++k)
    area += (curve[k].error - curve[k - 1].error) * (curve[k].fraction + curve[k - 1].fraction) / 2;
  CHECK(area / 0.08 == Approx(summarise_errors(errors).auc).margin(1e-3));
}
