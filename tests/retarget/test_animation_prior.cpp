#include <Eigen/Cholesky>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/retarget/animation_prior_training.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::TempDir;

namespace {

// Two components over 2 shapes x (1 + 2 history frames).
AnimationPrior small_prior() {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covs;
  for (int k = 0; k < 2; ++k) {
    Eigen::MatrixXd a(6, 6);
    for (int i = 0; i < 36; ++i) a.data()[i] = 0.2 * g(rng);
    covs.push_back(a * a.transpose() + 0.05 * Eigen::MatrixXd::Identity(6, 6));
    means.push_back(Eigen::VectorXd::Constant(6, 0.2 + 0.5 * k));
  }
  return AnimationPrior({"jawOpen", "eyeBlinkLeft"}, 2, Eigen::Vector2d(0.3, 0.7), means, covs, "test prior");
}

double gaussian_log(const Eigen::VectorXd& x, const Eigen::VectorXd& mean, const Eigen::MatrixXd& cov) {
  const Eigen::LLT<Eigen::MatrixXd> llt(cov);
  const Eigen::VectorXd z = llt.matrixL().solve(x - mean);
  return -0.5 * z.squaredNorm() - 0.5 * x.size() * std::log(2 * 3.14159265358979323846) -
         Eigen::MatrixXd(llt.matrixL()).diagonal().array().log().sum();
}

}  // namespace

TEST_CASE("animation prior: -ln N is the mixture density, with marginals for a short history") {
  const AnimationPrior prior = small_prior();
  const Eigen::Vector2d b(0.3, 0.1), p1(0.25, 0.15), p2(0.2, 0.2);
  Eigen::VectorXd x(6);
  x << b, p1, p2;
  const double direct = -std::log(0.3 * std::exp(gaussian_log(x, prior.means()[0], prior.covariances()[0])) +
                                  0.7 * std::exp(gaussian_log(x, prior.means()[1], prior.covariances()[1])));
  CHECK(prior.negative_log_density(b, {p1, p2}) == Approx(direct).epsilon(1e-10));
  const double marginal =
      -std::log(0.3 * std::exp(gaussian_log(b, prior.means()[0].head(2), prior.covariances()[0].topLeftCorner(2, 2))) +
                0.7 * std::exp(gaussian_log(b, prior.means()[1].head(2), prior.covariances()[1].topLeftCorner(2, 2))));
  CHECK(prior.negative_log_density(b, {}) == Approx(marginal).epsilon(1e-10));
}

TEST_CASE("animation prior: the majoriser bounds -ln N and touches it (value and gradient) at b0") {
  const AnimationPrior prior = small_prior();
  const std::vector<Eigen::VectorXd> history = {Eigen::Vector2d(0.4, 0.3), Eigen::Vector2d(0.5, 0.2)};
  const Eigen::Vector2d b0(0.35, 0.6);
  const AnimationPrior::Quadratic q = prior.majorizer(b0, history);
  auto bound = [&](const Eigen::VectorXd& b) { return 0.5 * (b - q.centre).dot(q.hessian * (b - q.centre)); };
  const double offset = prior.negative_log_density(b0, history) - bound(b0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.5, 1.5);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d b(u(rng), u(rng));
    CHECK(bound(b) + offset >= prior.negative_log_density(b, history) - 1e-9);
  }
  for (int k = 0; k < 2; ++k) {
    Eigen::Vector2d step = Eigen::Vector2d::Zero();
    step(k) = 1e-6;
    const double numeric =
        (prior.negative_log_density(b0 + step, history) - prior.negative_log_density(b0 - step, history)) / 2e-6;
    const double analytic = (q.hessian * (b0 - q.centre))(k);
    CHECK(analytic == Approx(numeric).epsilon(1e-5));
  }
}

TEST_CASE("animation prior: model file round trip, version check, corrupt sections") {
  TempDir dir;
  const AnimationPrior prior = small_prior();
  ModelFile file;
  prior.write(file);
  file.save(dir / "p.ftm");
  const AnimationPrior back = AnimationPrior::read(ModelFile::load(dir / "p.ftm"));
  CHECK(back.names() == prior.names());
  CHECK(back.history() == 2);
  CHECK(back.description() == "test prior");
  CHECK(back.negative_log_density(Eigen::Vector2d(0.1, 0.2), {}) ==
        Approx(prior.negative_log_density(Eigen::Vector2d(0.1, 0.2), {})));

  ModelFile newer;
  ByteWriter payload;
  payload.u32(1);
  newer.add(AnimationPrior::kSectionTag, AnimationPrior::kSectionVersion + 1, payload);
  CHECK_THROWS_WITH(AnimationPrior::read(newer), Catch::Contains("newer facetrack"));
  ModelFile truncated;
  truncated.add(AnimationPrior::kSectionTag, AnimationPrior::kSectionVersion, payload);
  CHECK_THROWS_WITH(AnimationPrior::read(truncated), Catch::Contains("section ANIM") && Catch::Contains("truncated"));
  CHECK_THROWS_WITH(AnimationPrior::read(ModelFile()), Catch::Contains("no ANIM section"));
}

TEST_CASE("synthetic animation is smooth, in [0, 1], and trains a prior") {
  const std::vector<std::string> names = {"jawOpen",       "mouthClose", "eyeBlinkLeft",
                                          "eyeBlinkRight", "jawLeft",    "jawRight"};
  SyntheticAnimationOptions options;
  const Eigen::MatrixXd a = synthesize_animation(names, 3000, options);
  CHECK(a.minCoeff() >= 0.0);
  CHECK(a.maxCoeff() <= 1.0);
  CHECK(a.col(0).maxCoeff() > 0.3);                       // the jaw moves
  CHECK((a.col(1) - a.col(0)).maxCoeff() <= 1e-12);       // mouthClose <= jawOpen
  CHECK((a.col(2) - a.col(3)).cwiseAbs().mean() < 0.05);  // blinks together
  // No jumps at 30 fps (blinks, columns 2-3, close in a few frames, as real ones do).
  for (int j : {0, 1, 4, 5}) CHECK((a.col(j).tail(2999) - a.col(j).head(2999)).cwiseAbs().maxCoeff() < 0.5);
  CHECK(synthesize_animation(names, 100, options) == synthesize_animation(names, 100, options));  // seeded

  AnimationPriorTrainingOptions training;
  training.components = 3;
  training.max_samples = 2000;
  const AnimationPrior prior = train_animation_prior({a}, names, training, "synthetic");
  CHECK(prior.num_components() >= 1);
  CHECK(std::isfinite(prior.negative_log_density(a.row(10).transpose(), {a.row(9).transpose(), a.row(8).transpose()})));
  training.components = 1000;
  CHECK_THROWS_WITH(train_animation_prior({a}, names, training, ""), Catch::Contains("too few"));
}
