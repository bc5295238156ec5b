#include <catch2/catch.hpp>
#include <functional>
#include <opencv2/imgproc.hpp>

#include "cross_correlation.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/models/shape_model_training.hpp"
#include "facetrack/patches/patch_expert_training.hpp"
#include "facetrack/patches/reference_frame.hpp"
#include "linear_svm.hpp"
#include "neural_expert.hpp"
#include "logistic.hpp"
#include "model_fixtures.hpp"
#include "synthetic_faces.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

TEST_CASE("direct normalised cross-correlation equals OpenCV's TM_CCOEFF_NORMED") {
  cv::RNG rng(5);
  for (int window : {3, 9, 15}) {
    cv::Mat region(window + 10, window + 10, CV_32F), templ(11, 11, CV_32F);
    rng.fill(region, cv::RNG::UNIFORM, 0, 255);
    rng.fill(templ, cv::RNG::NORMAL, 0, 1);
    templ -= cv::mean(templ)[0];
    cv::Mat ours, theirs;
    detail::normalised_cross_correlation(region, templ, ours);
    cv::matchTemplate(region, templ, theirs, cv::TM_CCOEFF_NORMED);
    REQUIRE(ours.size() == theirs.size());
    CHECK(cv::norm(ours, theirs, cv::NORM_INF) < 1e-4);
  }
  // A flat region correlates with nothing.
  cv::Mat flat(15, 15, CV_32F, cv::Scalar(7)), templ(11, 11, CV_32F), out;
  rng.fill(templ, cv::RNG::NORMAL, 0, 1);
  detail::normalised_cross_correlation(flat, templ - cv::mean(templ)[0], out);
  CHECK(cv::countNonZero(out) == 0);
}

namespace {

// The normalised cross-correlation by its definition, in double: each window's patch minus its
// mean, correlated with the (zero-mean) template, over both norms.
cv::Mat reference_correlation(const cv::Mat& region, const cv::Mat& templ) {
  const int size = templ.rows, window = region.rows - size + 1;
  cv::Mat out(window, window, CV_64F);
  double template_squares = 0.0;
  for (int i = 0; i < size; ++i)
    for (int j = 0; j < size; ++j) template_squares += double(templ.at<float>(i, j)) * templ.at<float>(i, j);
  for (int r = 0; r < window; ++r)
    for (int c = 0; c < window; ++c) {
      double mean = 0.0;
      for (int i = 0; i < size; ++i)
        for (int j = 0; j < size; ++j) mean += region.at<float>(r + i, c + j);
      mean /= size * size;
      double dot = 0.0, squares = 0.0;
      for (int i = 0; i < size; ++i)
        for (int j = 0; j < size; ++j) {
          const double v = region.at<float>(r + i, c + j) - mean;
          dot += v * templ.at<float>(i, j);
          squares += v * v;
        }
      out.at<double>(r, c) = dot / std::sqrt(template_squares * squares);
    }
  return out;
}

// How many landmarks of the faces (each image passed through `change` first, if given) have a
// response map, searched from a pixel off the truth, that peaks within a pixel of the truth.
int peaks_within_a_pixel(const PatchExperts& experts, const ShapeModel& model, const std::vector<LabelledImage>& faces,
                         const std::function<cv::Mat(const cv::Mat&)>& change = {}) {
  const ReferenceFrame& frame = experts.scale(0).frame;
  int close = 0;
  for (const auto& face : faces) {
    const cv::Mat image = change ? change(face.image) : face.image;
    const SimilarityTransform to_frame = frame.image_to_frame(align_similarity(model.mean_shape(), face.shape));
    const std::vector<cv::Mat> warped = patch_channels(frame.warp(image, to_frame), experts.num_channels());
    const Shape2D truth = to_frame.apply(face.shape);
    for (int i = 0; i < 68; ++i) {
      const Eigen::Vector2d t = truth.row(i).transpose();
      const ResponseMap map = experts.response(warped, 0, i, t + Eigen::Vector2d(1.0, -1.0), 7);
      cv::Point peak;
      cv::minMaxLoc(map.probability, nullptr, nullptr, nullptr, &peak);
      close += (map.origin + Eigen::Vector2d(peak.x, peak.y) - t).norm() <= 1.0;
    }
  }
  return close;
}

}  // namespace

TEST_CASE("the correlation's every window size (row kernels and flat loop) equals the plain definition") {
  // Windows up to 8 take the AVX2 row kernels on a CPU that has them, larger ones the flat loop.
  // The float multiply-adds of the correlation bound the agreement: about 1e-7 relative to
  // sum |v t| over 121 terms, below 1e-5 of the coefficient for these regions (the offset one
  // has a mean 30 times its deviation, which the variance's difference in double must survive).
  cv::RNG rng(7);
  for (const double offset : {0.0, 200.0})
    for (int window = 1; window <= 9; ++window) {
      cv::Mat region(window + 10, window + 10, CV_32F), templ(11, 11, CV_32F);
      rng.fill(region, cv::RNG::UNIFORM, offset, offset + (offset > 0 ? 25 : 255));
      rng.fill(templ, cv::RNG::NORMAL, 0, 1);
      templ -= cv::mean(templ)[0];
      cv::Mat ours, expected = reference_correlation(region, templ);
      detail::normalised_cross_correlation(region, templ, ours);
      ours.convertTo(ours, CV_64F);
      INFO("window " << window << ", offset " << offset);
      REQUIRE(ours.size() == expected.size());
      CHECK(cv::norm(ours, expected, cv::NORM_INF) < 1e-5);
    }
}

TEST_CASE("the calibration's logistic equals 1 / (1 + exp(-(alpha v + beta))) to 1e-6, also far out") {
  // Every remainder length after the 8-lane blocks, and arguments from -200 to 200 (beyond
  // float's exp range both ways).
  for (int count : {1, 7, 8, 9, 49, 50}) {
    std::vector<float> values(static_cast<std::size_t>(count));
    for (int k = 0; k < count; ++k) values[k] = -1.0f + 2.0f * static_cast<float>(k) / std::max(1, count - 1);
    for (const float alpha : {0.5f, 30.0f, 200.0f}) {
      std::vector<float> ours = values;
      const float beta = -0.3f;
      detail::logistic_in_place(ours.data(), count, alpha, beta);
      for (int k = 0; k < count; ++k) {
        const double expected = 1.0 / (1.0 + std::exp(-(double(alpha) * values[k] + beta)));
        INFO("count " << count << ", alpha " << alpha << ", value " << values[k]);
        CHECK(std::abs(ours[k] - expected) < 1e-6);
        CHECK(ours[k] >= 0.0f);
        CHECK(ours[k] <= 1.0f);
      }
    }
  }
}

TEST_CASE("patch normalisation gives zero mean and unit norm") {
  cv::Mat p = (cv::Mat_<float>(2, 2) << 1, 2, 3, 4);
  normalise_patch(p);
  CHECK(cv::mean(p)[0] == Approx(0.0).margin(1e-6));
  CHECK(cv::norm(p) == Approx(1.0));
}

TEST_CASE("the logistic fit recovers known parameters") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0), coin(0.0, 1.0);
  std::vector<double> x;
  std::vector<int> y;
  for (int i = 0; i < 20000; ++i) {
    const double v = u(rng);
    x.push_back(v);
    y.push_back(coin(rng) < 1.0 / (1.0 + std::exp(-(6.0 * v - 1.0))) ? 1 : 0);
  }
  double alpha = 0, beta = 0;
  detail::fit_logistic(x, y, alpha, beta);
  CHECK(alpha == Approx(6.0).epsilon(0.1));
  CHECK(beta == Approx(-1.0).epsilon(0.15));
}

TEST_CASE("a linear SVM separates separable data with the right sign") {
  Eigen::MatrixXf f(200, 2);
  std::vector<int> labels;
  for (int i = 0; i < 200; ++i) {
    f.row(i) << (i % 2 ? 1.0f : -1.0f) + 0.01f * (i % 7), 0.1f * (i % 5);
    labels.push_back(i % 2 ? 1 : -1);
  }
  const auto svm = detail::train_linear_svm(f, labels, 1.0, 1);
  int correct = 0;
  for (int i = 0; i < 200; ++i)
    correct += ((f.row(i).cast<double>() * svm.weights)(0) + svm.bias > 0) == (labels[i] > 0);
  CHECK(correct == 200);
}

// The training set the experts' tests share: a shape model of synthetic shapes, 40 blob faces
// drawn from it, and training options for one scale (each test adds its own).
struct SyntheticTrainingSet {
  ShapeModel model = synthetic_shape_model(200, 21);
  std::vector<LabelledImage> faces = synthetic_blob_faces(model, 40, 22);
  PatchTrainingOptions options = [] {
    PatchTrainingOptions o;
    o.scales = {30.0};
    return o;
  }();
};

TEST_CASE("patch experts trained on synthetic faces peak at the landmarks; file round trip") {
  SyntheticTrainingSet set;
  const ShapeModel& model = set.model;
  const auto& faces = set.faces;
  PatchTrainingOptions& options = set.options;
  const PatchExperts experts = train_patch_experts(faces, model, options);
  REQUIRE(experts.num_scales() == 1);
  REQUIRE(experts.num_landmarks() == 68);

  // On a new face, each landmark's response map peaks within a pixel of the truth.
  CHECK(peaks_within_a_pixel(experts, model, synthetic_blob_faces(model, 3, 23)) >= 0.9 * 3 * 68);

  // Trained again, the experts are the same to the bit, however the landmarks were shared out
  // among the threads (liblinear's global rand() is seeded per expert).
  const PatchExperts again = train_patch_experts(faces, model, options);
  int identical = 0;
  for (int i = 0; i < 68; ++i) {
    const PatchExpert& a = experts.scale(0).experts[static_cast<std::size_t>(i)];
    const PatchExpert& b = again.scale(0).experts[static_cast<std::size_t>(i)];
    bool same = a.alpha == b.alpha && a.beta == b.beta;
    for (int c = 0; c < experts.num_channels(); ++c)
      same = same && cv::norm(a.weights[c], b.weights[c], cv::NORM_INF) == 0;
    identical += same;
  }
  CHECK(identical == 68);

  TempDir dir;
  ModelFile file;
  experts.write(file);
  file.save(dir / "p.ftm");
  const PatchExperts back = PatchExperts::read(ModelFile::load(dir / "p.ftm"));
  REQUIRE(back.num_scales() == 1);
  CHECK(back.patch_size() == 11);
  REQUIRE(back.num_channels() == experts.num_channels());
  for (int c = 0; c < experts.num_channels(); ++c)
    CHECK(cv::norm(back.scale(0).experts[7].weights[c], experts.scale(0).experts[7].weights[c], cv::NORM_INF) == 0);
  CHECK(back.scale(0).experts[7].alpha == experts.scale(0).experts[7].alpha);
  CHECK(back.scale(0).frame.size == experts.scale(0).frame.size);
  CHECK_THROWS_WITH(PatchExperts::read(ModelFile()), Catch::Contains("no PTCH section"));
}

TEST_CASE("the orientation channels split the gradient magnitude by the edges' direction") {
  // A vertical edge (horizontal gradient) and a horizontal edge, each 40 grey levels high.
  cv::Mat vertical = cv::Mat::zeros(21, 21, CV_8U), horizontal = cv::Mat::zeros(21, 21, CV_8U);
  vertical.colRange(10, 21).setTo(40);
  horizontal.rowRange(10, 21).setTo(40);
  for (int bins = 2; bins <= 4; ++bins) {
    const std::vector<cv::Mat> v = patch_channels(vertical, 2 + bins), h = patch_channels(horizontal, 2 + bins);
    REQUIRE(v.size() == static_cast<std::size_t>(2 + bins));
    cv::Mat sum = cv::Mat::zeros(v[1].size(), CV_32F);
    for (int b = 0; b < bins; ++b) sum += v[2 + b];
    CHECK(cv::norm(sum, v[1], cv::NORM_INF) < 1e-3);   // the bins share out the magnitude
    CHECK(cv::norm(v[2], v[1], cv::NORM_INF) < 1e-3);  // all of it in bin 0 (0 degrees)
    // The horizontal edge's gradient points at 90 degrees: bin bins / 2 (for 3 bins, between 1 and 2).
    const double at_90 =
        bins % 2 == 0 ? h[2 + bins / 2].at<float>(10, 10) : h[3].at<float>(10, 10) + h[4].at<float>(10, 10);
    CHECK(h[1].at<float>(10, 10) > 100.0f);
    CHECK(at_90 == Approx(h[1].at<float>(10, 10)).epsilon(1e-3));
    CHECK(h[2].at<float>(10, 10) == Approx(0.0).margin(1e-2));
  }
  CHECK_FALSE(valid_patch_channels(3));
  CHECK_FALSE(valid_patch_channels(7));
  CHECK(valid_patch_channels(6));
}

TEST_CASE("patch experts with orientation channels peak at the landmarks; file round trip") {
  SyntheticTrainingSet set;
  const ShapeModel& model = set.model;
  const auto& faces = set.faces;
  PatchTrainingOptions& options = set.options;
  options.channels = 6;
  const PatchExperts experts = train_patch_experts(faces, model, options);
  REQUIRE(experts.num_channels() == 6);

  const auto test_faces = synthetic_blob_faces(model, 3, 23);
  CHECK(peaks_within_a_pixel(experts, model, test_faces) >= 0.9 * 3 * 68);

  TempDir dir;
  ModelFile file;
  experts.write(file);
  file.save(dir / "p6.ftm");
  const ModelFile loaded = ModelFile::load(dir / "p6.ftm");
  CHECK(loaded.section(PatchExperts::kSectionTag).version == PatchExperts::kSectionVersion);
  const PatchExperts back = PatchExperts::read(loaded);
  REQUIRE(back.num_channels() == 6);
  for (int c = 0; c < 6; ++c)
    CHECK(cv::norm(back.scale(0).experts[30].weights[c], experts.scale(0).experts[30].weights[c], cv::NORM_INF) == 0);
  CHECK(back.scale(0).experts[30].beta == experts.scale(0).experts[30].beta);
}

TEST_CASE("patch experts trained on augmented copies still peak at the landmarks, repeatably") {
  SyntheticTrainingSet set;
  const ShapeModel& model = set.model;
  const auto& faces = set.faces;
  PatchTrainingOptions& options = set.options;
  const PatchExperts plain = train_patch_experts(faces, model, options);
  PatchAugmentationOptions& a = options.augmentation;
  a.copies = 2;
  a.max_shading = 0.3;
  a.max_gamma = 1.5;
  a.max_blur = 1.0;
  a.max_noise = 6.0;
  a.min_jpeg_quality = 40;
  const PatchExperts augmented = train_patch_experts(faces, model, options);

  // Tested on faces that are themselves darkened by a gamma and noisy.
  cv::RNG rng(5);
  const auto darkened_and_noisy = [&](const cv::Mat& image) {
    cv::Mat changed;
    image.convertTo(changed, CV_32F, 1.0 / 255.0);
    cv::pow(changed, 1.4, changed);
    cv::Mat noise(changed.size(), CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 4.0 / 255.0);
    changed += noise;
    changed.convertTo(changed, CV_8U, 255.0);
    return changed;
  };
  CHECK(peaks_within_a_pixel(augmented, model, synthetic_blob_faces(model, 3, 23), darkened_and_noisy) >=
        0.9 * 3 * 68);

  // The changes are drawn up front (noise included), so training again gives the same bits;
  // and they change what is learned.
  const PatchExperts again = train_patch_experts(faces, model, options);
  int identical = 0, same_as_plain = 0;
  for (int i = 0; i < 68; ++i) {
    const auto& e = augmented.scale(0).experts[static_cast<std::size_t>(i)];
    identical +=
        e.alpha == again.scale(0).experts[static_cast<std::size_t>(i)].alpha &&
        cv::norm(e.weights[0], again.scale(0).experts[static_cast<std::size_t>(i)].weights[0], cv::NORM_INF) == 0;
    same_as_plain +=
        cv::norm(e.weights[0], plain.scale(0).experts[static_cast<std::size_t>(i)].weights[0], cv::NORM_INF) == 0;
  }
  CHECK(identical == 68);
  CHECK(same_as_plain == 0);
}

TEST_CASE("the nonlinear experts' gradients equal the numeric derivatives of their objective") {
  cv::RNG rng(3);
  const int rows = 20, features = 6, units = 3;
  Eigen::MatrixXf x(rows, features);
  Eigen::VectorXf y(rows);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < features; ++c) x(r, c) = static_cast<float>(rng.gaussian(1.0));
    y(r) = static_cast<float>(r % 3 == 0);
  }
  detail::NeuralExpertWeights net;
  net.hidden = Eigen::MatrixXf::NullaryExpr(features, units, [&] { return static_cast<float>(rng.gaussian(0.5)); });
  net.hidden_bias = Eigen::VectorXf::NullaryExpr(units, [&] { return static_cast<float>(rng.gaussian(0.5)); });
  net.output = Eigen::VectorXf::NullaryExpr(units, [&] { return static_cast<float>(rng.gaussian(1.0)); });
  net.output_bias = 0.3f;
  const float decay = 0.05f;
  const detail::NeuralExpertGradients g = detail::neural_expert_gradients(net, x, y, decay);
  // Central differences of the loss, each parameter in turn (float: a step of 1e-2 keeps the
  // truncation and the rounding both near 1e-4 of these gradients).
  const auto numeric = [&](float& parameter) {
    const float kept = parameter, h = 1e-2f;
    parameter = kept + h;
    const double up = detail::neural_expert_gradients(net, x, y, decay).loss;
    parameter = kept - h;
    const double down = detail::neural_expert_gradients(net, x, y, decay).loss;
    parameter = kept;
    return (up - down) / (2.0 * h);
  };
  for (int u = 0; u < units; ++u) {
    for (int f = 0; f < features; ++f) CHECK(g.hidden(f, u) == Approx(numeric(net.hidden(f, u))).margin(2e-4));
    CHECK(g.hidden_bias(u) == Approx(numeric(net.hidden_bias(u))).margin(2e-4));
    CHECK(g.output(u) == Approx(numeric(net.output(u))).margin(2e-4));
  }
  CHECK(g.output_bias == Approx(numeric(net.output_bias)).margin(2e-4));
  // The loss itself: log 2 per row for a net whose score is 0 everywhere, without decay.
  detail::NeuralExpertWeights zero = net;
  zero.output.setZero();
  zero.output_bias = 0.0f;
  CHECK(detail::neural_expert_gradients(zero, x, y, 0.0f).loss == Approx(std::log(2.0)).epsilon(1e-6));
}

TEST_CASE("nonlinear patch experts peak at the landmarks, score as their formula says, and round-trip") {
  SyntheticTrainingSet set;
  const ShapeModel& model = set.model;
  const auto& faces = set.faces;
  PatchTrainingOptions& options = set.options;
  options.channels = 2;
  options.hidden_units = 4;
  options.neural_epochs = 10;
  const PatchExperts experts = train_patch_experts(faces, model, options);
  REQUIRE(experts.hidden_units() == 4);
  const PatchExpert& expert = experts.scale(0).experts[20];
  REQUIRE(expert.is_neural());
  CHECK(expert.weights.empty());
  CHECK(peaks_within_a_pixel(experts, model, synthetic_blob_faces(model, 3, 23)) >= 0.9 * 3 * 68);

  // The score at one position by the formula at PatchExpert, from OpenCV's correlation.
  const auto face = synthetic_blob_faces(model, 1, 24).front();
  const ReferenceFrame& frame = experts.scale(0).frame;
  const SimilarityTransform to_frame = frame.image_to_frame(align_similarity(model.mean_shape(), face.shape));
  const std::vector<cv::Mat> channels = patch_channels(frame.warp(face.image, to_frame), 2);
  const Eigen::Vector2d at = to_frame.apply(face.shape).row(20).transpose().array().round();
  double expected = 0.0;
  for (const PatchNeuron& neuron : expert.neurons) {
    double unit = neuron.bias;
    for (int c = 0; c < 2; ++c) {
      cv::Mat patch, ncc;
      cv::getRectSubPix(channels[c], cv::Size(11, 11), cv::Point2f(float(at.x()), float(at.y())), patch, CV_32F);
      cv::matchTemplate(patch, neuron.weights[c], ncc, cv::TM_CCOEFF_NORMED);
      unit += cv::norm(neuron.weights[c]) * ncc.at<float>(0, 0);
    }
    expected += neuron.output_weight / (1.0 + std::exp(-unit));
  }
  CHECK(experts.score_map(channels, 0, 20, at, 1).at<float>(0, 0) == Approx(expected).epsilon(1e-4));

  // Trained again: the same to the bit (each expert's own seeded draws).
  const PatchExperts again = train_patch_experts(faces, model, options);
  const PatchExpert& twin = again.scale(0).experts[20];
  CHECK(twin.alpha == expert.alpha);
  CHECK(cv::norm(twin.neurons[3].weights[1], expert.neurons[3].weights[1], cv::NORM_INF) == 0);

  TempDir dir;
  ModelFile file;
  experts.write(file);
  file.save(dir / "pn.ftm");
  const PatchExperts back = PatchExperts::read(ModelFile::load(dir / "pn.ftm"));
  REQUIRE(back.hidden_units() == 4);
  const PatchExpert& read_back = back.scale(0).experts[20];
  for (std::size_t u = 0; u < 4; ++u) {
    CHECK(read_back.neurons[u].bias == expert.neurons[u].bias);
    CHECK(read_back.neurons[u].output_weight == expert.neurons[u].output_weight);
    for (int c = 0; c < 2; ++c)
      CHECK(cv::norm(read_back.neurons[u].weights[c], expert.neurons[u].weights[c], cv::NORM_INF) == 0);
  }
  CHECK(read_back.beta == expert.beta);
  const cv::Mat before = experts.response(channels, 0, 20, at, 7).probability;
  CHECK(cv::norm(back.response(channels, 0, 20, at, 7).probability, before, cv::NORM_INF) == 0);
}

TEST_CASE("a version-3 section (linear experts, no unit counts) is still read; too many units are refused") {
  // Version 3's layout: one scale of one expert, two channels.
  const auto section = [](std::uint32_t version, std::uint32_t units) {
    ByteWriter out;
    out.i32(3);  // patch size
    out.i32(2);  // channels
    out.u32(1);  // scales
    for (double v : {30.0, 1.0, 0.0, 5.0, 5.0}) out.f64(v);
    out.i32(10);
    out.i32(10);
    out.u32(1);  // experts
    if (version >= 4) out.u32(units);
    Eigen::MatrixXf templ(3, 3);
    templ << 1, 0, -1, 2, 0, -2, 1, 0, -1;
    out.matrix_f32(templ);
    out.matrix_f32(templ.transpose());
    out.f64(2.0);
    out.f64(-1.0);
    ModelFile file;
    file.add(PatchExperts::kSectionTag, version, out);
    return file;
  };
  const PatchExperts old = PatchExperts::read(section(3, 0));
  CHECK(old.hidden_units() == 0);
  REQUIRE(old.scale(0).experts.size() == 1);
  CHECK(old.scale(0).experts[0].weights[1].at<float>(0, 1) == 2.0f);
  CHECK(old.scale(0).experts[0].beta == -1.0);
  CHECK(PatchExperts::read(section(4, 0)).scale(0).experts[0].alpha == 2.0);
  CHECK_THROWS_WITH(PatchExperts::read(section(4, kMaxNeurons + 1)), Catch::Contains("bad number of hidden units"));
  CHECK_THROWS_WITH(PatchExperts::read(section(5, 0)), Catch::Contains("newer facetrack"));
}

TEST_CASE("patch training options are validated") {
  PatchTrainingOptions options;
  options.patch_size = 10;
  CHECK_THROWS_AS(options.validate(), Error);
  options = {};
  options.scales.clear();
  CHECK_THROWS_AS(options.validate(), Error);
  options = {};
  options.svm_cost = 0;
  CHECK_THROWS_AS(options.validate(), Error);
  options = {};
  options.hidden_units = kMaxNeurons + 1;
  CHECK_THROWS_WITH(options.validate(), Catch::Contains("hidden_units"));
  options = {};
  options.hidden_units = 4;
  options.neural_epochs = 0;
  CHECK_THROWS_WITH(options.validate(), Catch::Contains("neural_epochs"));
  for (const auto& bad : std::vector<std::function<void(PatchAugmentationOptions&)>>{
           [](auto& a) { a.copies = 0; }, [](auto& a) { a.max_shading = -0.1; }, [](auto& a) { a.max_gamma = 0.5; },
           [](auto& a) { a.max_blur = 6.0; }, [](auto& a) { a.max_noise = -1.0; },
           [](auto& a) { a.min_jpeg_quality = 99; }}) {
    options = {};
    bad(options.augmentation);
    CHECK_THROWS_WITH(options.validate(), Catch::Contains("patch experts:"));
  }
  options = {};
  CHECK_FALSE(options.augmentation.changes_appearance());
  options.augmentation.max_gamma = 1.2;
  CHECK(options.augmentation.changes_appearance());
  CHECK_NOTHROW(options.validate());
}

TEST_CASE("the reference-frame warp does not depend on how much photo lies around the face") {
  // The warp cuts out the part of the image its frame covers before shrinking it; the same face
  // on a small canvas and on a large one must give the same frame.
  cv::Mat face(300, 300, CV_8U);
  cv::randu(face, 0, 255);
  cv::GaussianBlur(face, face, cv::Size(0, 0), 4.0);
  cv::Mat canvas(1200, 1400, CV_8U, cv::Scalar(0));
  const cv::Point offset(517, 402);
  face.copyTo(canvas(cv::Rect(offset, face.size())));

  ReferenceFrame frame;
  frame.size = cv::Size(40, 40);
  // Scales at which the rotated frame stays on the face (so that neither warp meets a border),
  // from no shrinking to one that needs two pyramid levels.
  for (double scale : {0.9, 0.35, 0.2}) {
    // Image -> frame: the face's centre (150, 150) to the frame's (20, 20), turned by 0.2 rad.
    const SimilarityTransform on_face = SimilarityTransform{1.0, 0.0, 20.0, 20.0} *
                                        SimilarityTransform::from_scale_rotation(scale, 0.2, 0.0, 0.0) *
                                        SimilarityTransform{1.0, 0.0, -150.0, -150.0};
    const SimilarityTransform on_canvas =
        on_face * SimilarityTransform{1.0, 0.0, static_cast<double>(-offset.x), static_cast<double>(-offset.y)};
    cv::Mat a = frame.warp(face, on_face), b = frame.warp(canvas, on_canvas);
    cv::Mat diff;
    cv::absdiff(a, b, diff);
    INFO("scale " << scale << ": mean " << cv::mean(diff)[0] << ", max " << cv::norm(diff, cv::NORM_INF));
    CHECK(cv::mean(diff)[0] < 0.5);
    CHECK(cv::norm(diff, cv::NORM_INF) <= 1.0);
  }
}
