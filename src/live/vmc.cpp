#include "facetrack/live/vmc.hpp"

#include <lo/lo.h>
#include <netdb.h>
#include <sys/socket.h>

#include <cctype>
#include <charconv>
#include <cmath>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"

namespace facetrack {

namespace {

int parse_port(const std::string& text, const std::string& whole) {
  int port = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), port);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || port < 1 || port > 65535)
    throw Error("'" + whole + "': the port must be a number in [1, 65535]");
  return port;
}

void check_resolves(const UdpEndpoint& endpoint, const std::string& whole) {
  addrinfo hints{};
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(endpoint.port);
  const int status = getaddrinfo(endpoint.host.c_str(), port.c_str(), &hints, &found);
  if (found) freeaddrinfo(found);
  if (status != 0) throw Error("'" + whole + "': cannot resolve the host (" + gai_strerror(status) + ")");
}

}  // namespace

UdpEndpoint parse_udp_endpoint(const std::string& text, int default_port) {
  UdpEndpoint endpoint;
  endpoint.port = default_port;
  std::string rest;
  if (!text.empty() && text.front() == '[') {
    const auto close = text.find(']');
    if (close == std::string::npos) throw Error("'" + text + "': an IPv6 address needs its closing ']'");
    endpoint.host = text.substr(1, close - 1);
    rest = text.substr(close + 1);
    if (!rest.empty() && rest.front() != ':') throw Error("'" + text + "': expected ':PORT' after ']'");
  } else {
    const auto colon = text.rfind(':');
    if (colon != std::string::npos && text.find(':') != colon)
      throw Error("'" + text + "': write an IPv6 address in brackets, [ADDRESS]:PORT");
    endpoint.host = text.substr(0, colon);
    if (colon != std::string::npos) rest = text.substr(colon);
  }
  if (endpoint.host.empty()) throw Error("'" + text + "': no host (expected HOST:PORT, e.g. 127.0.0.1:39539)");
  if (!rest.empty()) endpoint.port = parse_port(rest.substr(1), text);
  check_resolves(endpoint, text);
  return endpoint;
}

Eigen::Quaterniond unity_head_rotation(const Eigen::Quaterniond& face_rotation) {
  // Mirroring x turns a rotation about x into the same one and reverses those about y and z.
  Eigen::Quaterniond q(face_rotation.w(), face_rotation.x(), -face_rotation.y(), -face_rotation.z());
  return q.normalized();
}

void VmcOptions::validate() const {
  if (receiver.host.empty()) throw Error("VMC: no receiver host");
  if (receiver.port < 1 || receiver.port > 65535) throw Error("VMC: the port must be in [1, 65535]");
  if (!head_position.allFinite()) throw Error("VMC: the head position must be finite");
}

struct VmcSender::Address {
  lo_address address = nullptr;
  ~Address() {
    if (address) lo_address_free(address);
  }
};

VmcSender::VmcSender(VmcOptions options, std::vector<std::string> names)
    : options_(std::move(options)), names_(std::move(names)), address_(std::make_unique<Address>()) {
  options_.validate();
  if (options_.capitalise_names)
    for (auto& name : names_)
      if (!name.empty()) name[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(name[0])));
  const std::string port = std::to_string(options_.receiver.port);
  address_->address = lo_address_new_with_proto(LO_UDP, options_.receiver.host.c_str(), port.c_str());
  if (!address_->address) throw Error("VMC: cannot make the address " + options_.receiver.host + ":" + port);
}

VmcSender::~VmcSender() = default;

bool VmcSender::send(const LiveFace& face) {
  FACETRACK_CHECK(face.values.size() == names_.size());
  lo_bundle bundle = lo_bundle_new(LO_TT_IMMEDIATE);
  const auto add = [&](const char* path, lo_message message) { lo_bundle_add_message(bundle, path, message); };
  for (std::size_t j = 0; j < names_.size(); ++j) {
    lo_message value = lo_message_new();
    lo_message_add_string(value, names_[j].c_str());
    lo_message_add_float(value, static_cast<float>(face.values[j]));
    add("/VMC/Ext/Blend/Val", value);
  }
  add("/VMC/Ext/Blend/Apply", lo_message_new());
  const Eigen::Quaterniond q = unity_head_rotation(face.head);
  lo_message bone = lo_message_new();
  lo_message_add_string(bone, "Head");
  for (int k = 0; k < 3; ++k) lo_message_add_float(bone, options_.head_position(k));
  for (double c : {q.x(), q.y(), q.z(), q.w()}) lo_message_add_float(bone, static_cast<float>(c));
  add("/VMC/Ext/Bone/Pos", bone);
  lo_message ok = lo_message_new();
  lo_message_add_int32(ok, face.tracked ? 1 : 0);
  add("/VMC/Ext/OK", ok);
  lo_message time = lo_message_new();
  lo_message_add_float(time, static_cast<float>(face.time));
  add("/VMC/Ext/T", time);
  const int sent = lo_send_bundle(address_->address, bundle);
  lo_bundle_free_recursive(bundle);
  ++statistics_.bundles;
  if (sent < 0) {
    ++statistics_.send_failures;
    const char* message = lo_address_errstr(address_->address);
    statistics_.last_error = message ? message : "send failed";
    return false;
  }
  return true;
}

}  // namespace facetrack
