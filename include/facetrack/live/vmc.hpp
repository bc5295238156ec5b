#pragma once
// The VMC protocol (Virtual Motion Capture protocol, protocol.vmc.info): OSC over UDP, as VRM
// applications (VSeeFace, VMagicMirror, Warudo, EVMC4U in Unity, VMC4UE, VMC4B) receive an
// avatar's motion. One OSC bundle per frame holds, in this order:
//   /VMC/Ext/Blend/Val (string name, float value)  for every blendshape
//   /VMC/Ext/Blend/Apply
//   /VMC/Ext/Bone/Pos  (string "Head", float p.x p.y p.z, float q.x q.y q.z q.w)
//   /VMC/Ext/OK        (int 1 while a face is tracked, 0 when it is lost)
//   /VMC/Ext/T         (float seconds: the frame's time)
// The Head bone's rotation is its local rotation in Unity's left-handed axes (+x right, +y up,
// +z forward, the avatar facing +z), a unit quaternion; its position is VmcOptions::head_position.
// Sending goes through liblo (docs/dependencies.md): a receiver that is not there, or a send the
// operating system refuses, is counted in VmcStatistics and never stops the caller.

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "facetrack/live/live_face.hpp"

namespace facetrack {

// The port the protocol names for a receiving application (a "Marionette"; a "Performer" such as
// VSeeFace commonly listens for assistants on 39540).
constexpr int kVmcDefaultPort = 39539;

struct UdpEndpoint {
  std::string host;  // a name or a numeric IPv4/IPv6 address
  int port = kVmcDefaultPort;
};

// "HOST:PORT", "HOST" (default_port), "[IPV6]:PORT" or "[IPV6]". Throws Error naming the text for
// an empty host, a port that is not a number in [1, 65535], or a host that does not resolve.
UdpEndpoint parse_udp_endpoint(const std::string& text, int default_port = kVmcDefaultPort);

// The face-axes head rotation (live_face.hpp) as the local rotation of a Unity Head bone: the
// face's axes (+x its left) mirrored into Unity's (+x its right), q = (x, -y, -z, w).
Eigen::Quaterniond unity_head_rotation(const Eigen::Quaterniond& face_rotation);

struct VmcOptions {
  UdpEndpoint receiver{"127.0.0.1", kVmcDefaultPort};
  // Blendshape names as the avatar has them (ARKit's "eyeBlinkLeft"); true: with a capital first
  // letter ("EyeBlinkLeft"), as perfect-sync VRM models name their clips.
  bool capitalise_names = false;
  // The Head bone's local position (metres, Unity axes): receivers that apply bone positions
  // (EVMC4U's BonePositionSynchronize) put the head there relative to the neck.
  Eigen::Vector3f head_position = Eigen::Vector3f::Zero();

  void validate() const;  // throws Error
};

struct VmcStatistics {
  int bundles = 0;        // sent
  int send_failures = 0;  // refused by the operating system (no receiver, no route)
  std::string last_error;
};

class VmcSender {
 public:
  // `names`: the blendshapes in the order of LiveFace::values. Throws Error when the receiver's
  // address cannot be made.
  VmcSender(VmcOptions options, std::vector<std::string> names);
  ~VmcSender();
  VmcSender(const VmcSender&) = delete;
  VmcSender& operator=(const VmcSender&) = delete;

  // Sends one bundle for `face`. Returns false (and counts it) when the send failed; never throws
  // for a missing receiver.
  bool send(const LiveFace& face);
  const VmcStatistics& statistics() const { return statistics_; }
  const VmcOptions& options() const { return options_; }

 private:
  struct Address;
  VmcOptions options_;
  std::vector<std::string> names_;
  std::unique_ptr<Address> address_;
  VmcStatistics statistics_;
};

}  // namespace facetrack
