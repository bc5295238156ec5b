// libFuzzer harness: the animation prior's section (ANIM) on a model file with its checksum
// repaired, and the prior's evaluation on what reads, as the retargeter would use it.

#include <Eigen/Core>

#include "facetrack/core/model_file.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "fuzz_model_input.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace facetrack;
  const auto path = fuzz::write_model_input("prior.ftm", data, size);
  fuzz::expect_error_or_success([&] {
    const AnimationPrior prior = AnimationPrior::read(ModelFile::load(path));
    const Eigen::VectorXd b = Eigen::VectorXd::Constant(prior.num_shapes(), 0.25);
    prior.negative_log_density(b, {});
    prior.negative_log_density(b, std::vector<Eigen::VectorXd>(static_cast<std::size_t>(prior.history()), b));
    prior.majorizer(b, {});
  });
  return 0;
}
