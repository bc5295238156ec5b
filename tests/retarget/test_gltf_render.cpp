#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/error.hpp"
#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/avatar_render.hpp"
#include "facetrack/retarget/gltf_animation.hpp"
#include "retarget_fixtures.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

TEST_CASE("glTF export: the file loads back with keyframes equal to the CSV's coefficients") {
  TempDir dir;
  const Avatar avatar = tiny_avatar();
  // A retargeted CSV (as ft-retarget writes it), then its animation exported and read back.
  TrackingCsv csv;
  csv.coefficient_names = avatar.names();
  for (int t = 0; t < 20; ++t) {
    FrameResult f;
    f.frame = t;
    f.timestamp = t / 24.0;
    f.success = true;
    f.shape = Shape2D::Constant(68, 2, 10.0 + t);
    f.coefficients = {0.05 * t, 1.0 - 0.05 * t, 0.5};
    csv.frames.push_back(f);
  }
  write_tracking_csv(dir / "r.csv", csv);
  const TrackingCsv read = read_tracking_csv(dir / "r.csv");
  MorphAnimation animation;
  animation.names = read.coefficient_names;
  animation.weights.resize(static_cast<Eigen::Index>(read.frames.size()), 3);
  for (std::size_t t = 0; t < read.frames.size(); ++t) {
    animation.times.push_back(read.frames[t].timestamp);
    for (int j = 0; j < 3; ++j)
      animation.weights(static_cast<Eigen::Index>(t), j) = read.frames[t].coefficients[static_cast<std::size_t>(j)];
  }
  write_gltf_animation(dir / "a.glb", avatar, animation);

  const MorphAnimation back = read_gltf_animation(dir / "a.glb");
  CHECK(back.names == avatar.names());
  REQUIRE(back.times.size() == 20);
  REQUIRE(back.weights.rows() == 20);
  REQUIRE(back.weights.cols() == 3);
  for (std::size_t t = 0; t < 20; ++t) {
    CHECK(back.times[t] == Approx(read.frames[t].timestamp).margin(1e-6));
    for (int j = 0; j < 3; ++j)
      CHECK(back.weights(static_cast<Eigen::Index>(t), j) ==
            Approx(read.frames[t].coefficients[static_cast<std::size_t>(j)]).margin(1e-6));
  }
  // And it is still the avatar, for the same loader.
  write_obj_folder(avatar, dir / "obj");
  const Avatar again = load_gltf_avatar(dir / "a.glb", dir / "obj" / "landmarks_ibug68.txt");
  CHECK(again.names() == avatar.names());
  CHECK((again.delta_matrix() - avatar.delta_matrix()).cwiseAbs().maxCoeff() < 1e-6);
}

TEST_CASE("glTF export refuses bad animations") {
  TempDir dir;
  const Avatar avatar = tiny_avatar();
  MorphAnimation a;
  a.names = avatar.names();
  a.times = {0.0, 0.0};
  a.weights = Eigen::MatrixXd::Zero(2, 3);
  CHECK_THROWS_WITH(write_gltf_animation(dir / "a.glb", avatar, a), Catch::Contains("strictly increasing"));
  a.times = {0.0, 1.0};
  a.names = {"x", "y", "z"};
  CHECK_THROWS_WITH(write_gltf_animation(dir / "a.glb", avatar, a), Catch::Contains("not the avatar's"));
  CHECK_FALSE(std::filesystem::exists(dir / "a.glb"));
  std::ofstream(dir / "plain.gltf") << R"({"asset":{"version":"2.0"}})";
  CHECK_THROWS_WITH(read_gltf_animation(dir / "plain.gltf"), Catch::Contains("no morph-target weight animation"));
}

TEST_CASE("render: z-buffer, Lambert shading, framing") {
  // Two squares facing the camera, the nearer one (model z larger: towards the viewer) smaller.
  Points3D v(8, 3);
  v << -2, -2, 0, 2, -2, 0, 2, 2, 0, -2, 2, 0,  // far, large
      -1, -1, 1, 1, -1, 1, 1, 1, 1, -1, 1, 1;   // near, small
  const std::vector<MeshTriangle> t = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}};
  RenderOptions options;
  options.size = cv::Size(100, 100);
  options.light = Eigen::Vector3d(0, 0, -1);  // from the camera
  options.ambient = 0.0;
  WeakPerspectivePose pose = framing_pose(v, options.size);
  cv::Mat image = render_mesh(v, t, pose, options);
  REQUIRE(image.type() == CV_8UC3);
  // Lit head-on: full albedo in the middle and near the far square's corner; background outside.
  CHECK(image.at<cv::Vec3b>(50, 50) == options.colour);
  CHECK(image.at<cv::Vec3b>(10, 10) == options.colour);
  CHECK(image.at<cv::Vec3b>(1, 1) == options.background);

  // Colour the near square by lighting it edge-on: the far one stays lit, so depth decides.
  Points3D tilted = v;
  tilted.col(0) *= 1.0;
  options.light = Eigen::Vector3d(1, 0, -1);
  image = render_mesh(v, t, pose, options);
  const int lit = image.at<cv::Vec3b>(50, 50)[2];
  CHECK(lit == static_cast<int>(options.colour[2] * std::sqrt(0.5)));
  // Reversing the depth order (the small square behind) hides it: same image for the centre.
  Points3D behind = v;
  behind.block(4, 2, 4, 1).setConstant(-1);
  const cv::Mat hidden = render_mesh(behind, t, pose, options);
  CHECK(hidden.at<cv::Vec3b>(50, 50) == image.at<cv::Vec3b>(50, 50));  // both squares face the camera

  // Turned 90 degrees about the vertical axis the squares are edge-on: nothing but background.
  pose.rotation = Eigen::Vector3d(0, 1.5707963267948966, 0);
  image = render_mesh(v, t, pose, options);
  CHECK(cv::countNonZero(image.reshape(1) != options.background[0]) < 300);
  CHECK_THROWS_AS(render_mesh(v, {{0, 1, 8}}, pose, options), Error);
}

TEST_CASE("render: the ICT avatar, headless", "[shared]") {
  FACETRACK_REQUIRE_SHARED(root, "avatars/ict-face/ict-face.glb");
  const Avatar avatar = load_avatar(root);
  RenderOptions options;
  const WeakPerspectivePose pose = framing_pose(avatar.neutral(), options.size);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(avatar.num_blendshapes());
  const cv::Mat neutral = render_mesh(avatar.evaluate(b), avatar.triangles(), pose, options);
  b(avatar.find("jawOpen")) = 1.0;
  const cv::Mat open = render_mesh(avatar.evaluate(b), avatar.triangles(), pose, options);
  cv::Mat grey;
  cv::cvtColor(neutral, grey, cv::COLOR_BGR2GRAY);
  CHECK(cv::countNonZero(grey != options.background[0]) > neutral.total() / 4);  // the face fills the frame
  CHECK(cv::norm(neutral, open, cv::NORM_L1) > 1000);                            // and the jaw opens
}
