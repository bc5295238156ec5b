#pragma once
// A VMC receiver on the loopback interface for the tests and the latency benchmark: a liblo OSC
// server on a free UDP port of 127.0.0.1, decoding in its own thread every bundle that arrives
// into the messages it holds (liblo's own decoder, not the sender's code). Link ${LIBLO_LIBRARY}.

#include <lo/lo.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <variant>
#include <vector>

namespace facetrack::testing {

struct OscMessage {
  std::string path;
  std::string types;  // liblo's type tags, e.g. "sf"
  std::vector<std::variant<std::string, float, int>> args;
};

struct OscBundle {
  std::vector<OscMessage> messages;
  std::chrono::steady_clock::time_point received;
};

class VmcReceiver {
 public:
  VmcReceiver() {
    server_ = lo_server_new_with_proto(nullptr, LO_UDP, nullptr);
    if (!server_) throw std::runtime_error("VmcReceiver: cannot open a UDP server");
    port_ = lo_server_get_port(server_);
    lo_server_add_bundle_handlers(server_, &VmcReceiver::bundle_start, &VmcReceiver::bundle_end, this);
    lo_server_add_method(server_, nullptr, nullptr, &VmcReceiver::message, this);
    thread_ = std::thread([this] {
      while (!stop_) lo_server_recv_noblock(server_, 20);
    });
  }
  ~VmcReceiver() {
    stop_ = true;
    thread_.join();
    lo_server_free(server_);
  }
  VmcReceiver(const VmcReceiver&) = delete;
  VmcReceiver& operator=(const VmcReceiver&) = delete;

  int port() const { return port_; }
  std::string endpoint() const { return "127.0.0.1:" + std::to_string(port_); }
  // The bundles received so far, in arrival order.
  std::vector<OscBundle> bundles() {
    std::lock_guard<std::mutex> lock(mutex_);
    return bundles_;
  }
  int loose_messages() {
    std::lock_guard<std::mutex> lock(mutex_);
    return loose_;
  }
  // Waits (at most `timeout`) until `count` bundles have arrived.
  bool wait_for(std::size_t count, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (bundles_.size() >= count) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }

 private:
  static int bundle_start(lo_timetag, void* self) {
    auto* r = static_cast<VmcReceiver*>(self);
    r->in_bundle_ = true;
    r->current_ = {};
    return 0;
  }
  static int bundle_end(void* self) {
    auto* r = static_cast<VmcReceiver*>(self);
    r->in_bundle_ = false;
    r->current_.received = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(r->mutex_);
    r->bundles_.push_back(std::move(r->current_));
    return 0;
  }
  // liblo's arguments point into the packet, 4-byte aligned, while union lo_arg holds doubles:
  // reading a member through the union pointer is a misaligned access (UBSan), so copy bytes.
  template <typename T>
  static T read_argument(const lo_arg* arg) {
    T value;
    std::memcpy(&value, arg, sizeof value);
    return value;
  }
  static int message(const char* path, const char* types, lo_arg** argv, int argc, lo_message, void* self) {
    auto* r = static_cast<VmcReceiver*>(self);
    OscMessage m{path, types ? types : "", {}};
    for (int i = 0; i < argc; ++i) {
      switch (types[i]) {
        case 's':
          m.args.emplace_back(std::string(reinterpret_cast<const char*>(argv[i])));
          break;
        case 'f':
          m.args.emplace_back(read_argument<float>(argv[i]));
          break;
        case 'i':
          m.args.emplace_back(read_argument<std::int32_t>(argv[i]));
          break;
        default:
          m.args.emplace_back(std::string("?"));
      }
    }
    if (r->in_bundle_) {
      r->current_.messages.push_back(std::move(m));
    } else {
      std::lock_guard<std::mutex> lock(r->mutex_);
      ++r->loose_;
    }
    return 0;  // handled (1 would pass it on to further handlers)
  }

  lo_server server_ = nullptr;
  int port_ = 0;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  bool in_bundle_ = false;  // only the server thread touches these two
  OscBundle current_;
  std::vector<OscBundle> bundles_;
  int loose_ = 0;
};

}  // namespace facetrack::testing
