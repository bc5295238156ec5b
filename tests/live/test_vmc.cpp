// The VMC sender: addresses, Unity axes, and the bundles a loopback receiver decodes.

#include <catch2/catch.hpp>
#include <cmath>

#include "facetrack/core/error.hpp"
#include "facetrack/live/vmc.hpp"
#include "vmc_receiver.hpp"

using namespace facetrack;
using facetrack::testing::VmcReceiver;

TEST_CASE("HOST:PORT is parsed, with the protocol's default port, and bad ones are refused") {
  CHECK(parse_udp_endpoint("127.0.0.1:9000").port == 9000);
  CHECK(parse_udp_endpoint("127.0.0.1:9000").host == "127.0.0.1");
  CHECK(parse_udp_endpoint("localhost").port == kVmcDefaultPort);
  CHECK(kVmcDefaultPort == 39539);
  CHECK(parse_udp_endpoint("[::1]:39540").host == "::1");
  CHECK(parse_udp_endpoint("[::1]").port == kVmcDefaultPort);
  for (const char* bad : {"", ":9000", "127.0.0.1:", "127.0.0.1:0", "127.0.0.1:65536", "127.0.0.1:90x", "127.0.0.1:-5",
                          "::1:9000", "[::1", "[::1]x", "300.1.2.3:9000"})
    CHECK_THROWS_AS(parse_udp_endpoint(bad), Error);
}

TEST_CASE("the Unity head rotation mirrors the face's x axis and stays a unit quaternion") {
  // The subject turns to their right: in Unity (+x right, +z forward) forward moves towards +x.
  const Eigen::Quaterniond unity = unity_head_rotation(head_rotation_in_face_axes({0, 0.4, 0}));
  const Eigen::Vector3d forward = unity * Eigen::Vector3d(0, 0, 1);
  CHECK(forward.x() == Approx(std::sin(0.4)));
  CHECK(unity.norm() == Approx(1.0));
  // Looking down: forward goes down (-y) in Unity too.
  CHECK((unity_head_rotation(head_rotation_in_face_axes({0.3, 0, 0})) * Eigen::Vector3d(0, 0, 1)).y() ==
        Approx(-std::sin(0.3)));
  // A positive roll in camera axes turns the image's up (-y) towards the image's right (+x),
  // which is the subject's left: the top of the head moves to the avatar's left, -x in Unity.
  const Eigen::Vector3d up = unity_head_rotation(head_rotation_in_face_axes({0, 0, 0.2})) * Eigen::Vector3d(0, 1, 0);
  CHECK(up.x() == Approx(-std::sin(0.2)));
}

TEST_CASE("each frame is one bundle: Blend/Val for every shape, Apply, the Head bone, OK and T") {
  VmcReceiver receiver;
  VmcOptions options;
  options.receiver = parse_udp_endpoint(receiver.endpoint());
  VmcSender sender(options, {"eyeBlinkLeft", "jawOpen"});
  LiveFace face;
  face.tracked = true;
  face.time = 1.25;
  face.values = {0.25, 0.75};
  face.head = head_rotation_in_face_axes({0.1, 0.2, 0.0});
  CHECK(sender.send(face));
  face.tracked = false;
  CHECK(sender.send(face));
  REQUIRE(receiver.wait_for(2, std::chrono::milliseconds(2000)));
  const auto bundles = receiver.bundles();
  CHECK(receiver.loose_messages() == 0);
  const auto& m = bundles[0].messages;
  REQUIRE(m.size() == 6);
  CHECK(m[0].path == "/VMC/Ext/Blend/Val");
  CHECK(m[0].types == "sf");
  CHECK(std::get<std::string>(m[0].args[0]) == "eyeBlinkLeft");
  CHECK(std::get<float>(m[0].args[1]) == Approx(0.25));
  CHECK(std::get<std::string>(m[1].args[0]) == "jawOpen");
  CHECK(m[2].path == "/VMC/Ext/Blend/Apply");
  CHECK(m[3].path == "/VMC/Ext/Bone/Pos");
  CHECK(m[3].types == "sfffffff");
  CHECK(std::get<std::string>(m[3].args[0]) == "Head");
  double norm = 0;
  for (int k = 4; k < 8; ++k) norm += std::pow(std::get<float>(m[3].args[static_cast<std::size_t>(k)]), 2);
  CHECK(std::sqrt(norm) == Approx(1.0).epsilon(1e-6));
  const Eigen::Quaterniond expected = unity_head_rotation(face.head);
  CHECK(std::get<float>(m[3].args[7]) == Approx(expected.w()));
  CHECK(m[4].path == "/VMC/Ext/OK");
  CHECK(std::get<int>(m[4].args[0]) == 1);
  CHECK(m[5].path == "/VMC/Ext/T");
  CHECK(std::get<float>(m[5].args[0]) == Approx(1.25));
  CHECK(std::get<int>(bundles[1].messages[4].args[0]) == 0);
  CHECK(sender.statistics().bundles == 2);
}

TEST_CASE("perfect-sync names are capitalised") {
  VmcReceiver receiver;
  VmcOptions options;
  options.receiver = parse_udp_endpoint(receiver.endpoint());
  options.capitalise_names = true;
  VmcSender sender(options, {"eyeBlinkLeft"});
  LiveFace face;
  face.values = {0.5};
  sender.send(face);
  REQUIRE(receiver.wait_for(1, std::chrono::milliseconds(2000)));
  CHECK(std::get<std::string>(receiver.bundles()[0].messages[0].args[0]) == "EyeBlinkLeft");
}

TEST_CASE("a receiver that is not there never stops the sender") {
  int free_port = 0;
  {
    VmcReceiver probe;  // a port that was free a moment ago, closed again
    free_port = probe.port();
  }
  VmcOptions options;
  options.receiver = parse_udp_endpoint("127.0.0.1:" + std::to_string(free_port));
  VmcSender sender(options, {"jawOpen"});
  LiveFace face;
  face.values = {0.5};
  for (int i = 0; i < 20; ++i) CHECK_NOTHROW(sender.send(face));
  CHECK(sender.statistics().bundles == 20);
  CHECK(sender.statistics().send_failures <= 20);
}
