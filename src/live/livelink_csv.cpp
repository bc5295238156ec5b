#include "facetrack/live/livelink_csv.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <random>

#include "facetrack/core/check.hpp"
#include "facetrack/core/csv.hpp"  // append_fixed: numbers in any locale
#include "facetrack/core/error.hpp"
#include "facetrack/core/geometry3d.hpp"
#include "facetrack/core/interrupt_cleanup.hpp"
#include "facetrack/core/model_file.hpp"

namespace fs = std::filesystem;

namespace facetrack {

namespace {

// Frames per second of the FF field. 60: the older LiveLinkFaceImporter always reads FF / 60,
// and the newer one infers 60 once some FF exceeds 30 (in any take over half a second from
// 00:00:00), so both read the right times; with 30 the older one would halve every fraction.
constexpr int kTimecodeRate = 60;
constexpr int kRotationColumns = 9;

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

}  // namespace

const std::array<const char*, 52>& live_link_face_blendshapes() {
  static const std::array<const char*, 52> names = {"EyeBlinkLeft",
                                                    "EyeLookDownLeft",
                                                    "EyeLookInLeft",
                                                    "EyeLookOutLeft",
                                                    "EyeLookUpLeft",
                                                    "EyeSquintLeft",
                                                    "EyeWideLeft",
                                                    "EyeBlinkRight",
                                                    "EyeLookDownRight",
                                                    "EyeLookInRight",
                                                    "EyeLookOutRight",
                                                    "EyeLookUpRight",
                                                    "EyeSquintRight",
                                                    "EyeWideRight",
                                                    "JawForward",
                                                    "JawRight",
                                                    "JawLeft",
                                                    "JawOpen",
                                                    "MouthClose",
                                                    "MouthFunnel",
                                                    "MouthPucker",
                                                    "MouthRight",
                                                    "MouthLeft",
                                                    "MouthSmileLeft",
                                                    "MouthSmileRight",
                                                    "MouthFrownLeft",
                                                    "MouthFrownRight",
                                                    "MouthDimpleLeft",
                                                    "MouthDimpleRight",
                                                    "MouthStretchLeft",
                                                    "MouthStretchRight",
                                                    "MouthRollLower",
                                                    "MouthRollUpper",
                                                    "MouthShrugLower",
                                                    "MouthShrugUpper",
                                                    "MouthPressLeft",
                                                    "MouthPressRight",
                                                    "MouthLowerDownLeft",
                                                    "MouthLowerDownRight",
                                                    "MouthUpperUpLeft",
                                                    "MouthUpperUpRight",
                                                    "BrowDownLeft",
                                                    "BrowDownRight",
                                                    "BrowInnerUp",
                                                    "BrowOuterUpLeft",
                                                    "BrowOuterUpRight",
                                                    "CheekPuff",
                                                    "CheekSquintLeft",
                                                    "CheekSquintRight",
                                                    "NoseSneerLeft",
                                                    "NoseSneerRight",
                                                    "TongueOut"};
  return names;
}

std::string live_link_face_header() {
  std::string header = "Timecode,BlendShapeCount";
  for (const char* name : live_link_face_blendshapes()) header += std::string(",") + name;
  for (const char* name : {"HeadYaw", "HeadPitch", "HeadRoll", "LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll",
                           "RightEyeYaw", "RightEyePitch", "RightEyeRoll"})
    header += std::string(",") + name;
  return header;
}

std::string live_link_face_timecode(double seconds) {
  // Whole thousandths of a frame, so that rounding carries into the seconds (59.9996 -> 00.000).
  const long long milli_frames = std::llround(std::max(0.0, seconds) * kTimecodeRate * 1000.0);
  const long long per_second = 1000LL * kTimecodeRate;
  const long long total_seconds = milli_frames / per_second, frame_part = milli_frames % per_second;
  char text[64];
  std::snprintf(text, sizeof text, "%02lld:%02lld:%02lld:%02lld.%03lld", total_seconds / 3600, total_seconds / 60 % 60,
                total_seconds % 60, frame_part / 1000, frame_part % 1000);
  return text;
}

Eigen::Vector3d live_link_face_head_angles(const Eigen::Quaterniond& face_rotation) {
  // Back to the tracking CSV's camera-axes angles, whose pitch is the face's own and whose yaw
  // and roll are the face's reversed (F = diag(1, -1, -1) turns rotations about y and z round).
  const Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Vector3d camera = matrix_to_euler(flip * face_rotation.toRotationMatrix() * flip);
  return {-camera.y(), camera.x(), -camera.z()};
}

LiveLinkCsvWriter::LiveLinkCsvWriter(fs::path path, const std::vector<std::string>& names)
    : path_(std::move(path)), target_(output_file(path_)) {
  const auto& arkit = live_link_face_blendshapes();
  for (const auto& name : names) {
    int column = -1;
    for (std::size_t k = 0; k < arkit.size(); ++k)
      if (lower(name) == lower(arkit[k])) column = static_cast<int>(k);
    columns_.push_back(column);
  }
  std::random_device entropy;
  temporary_ = target_;
  temporary_ += ".tmp-" + std::to_string(entropy());
  file_ = std::fopen(temporary_.c_str(), "wb");
  if (!file_) throw Error(path_.string() + ": cannot write (permission denied or read-only folder)");
  register_temporary_file(temporary_);
  const std::string header = live_link_face_header() + "\n";
  std::fwrite(header.data(), 1, header.size(), file_);
}

LiveLinkCsvWriter::~LiveLinkCsvWriter() {
  if (file_) {
    std::fclose(file_);
    std::error_code ec;
    fs::remove(temporary_, ec);
  }
  unregister_temporary_file(temporary_);
}

void LiveLinkCsvWriter::write(const LiveFace& face) {
  if (!file_) throw Error(path_.string() + ": write after close");
  FACETRACK_CHECK(face.values.size() == columns_.size());
  std::array<double, 52 + kRotationColumns> values{};
  for (std::size_t j = 0; j < columns_.size(); ++j)
    if (columns_[j] >= 0) values[static_cast<std::size_t>(columns_[j])] = face.values[j];
  const Eigen::Vector3d head = live_link_face_head_angles(face.head);
  for (int k = 0; k < 3; ++k) values[52 + static_cast<std::size_t>(k)] = head(k);
  std::string row = live_link_face_timecode(face.time) + ",61";
  for (double v : values) {
    row += ",";
    append_fixed(row, v, 8);
  }
  row += "\n";
  std::fwrite(row.data(), 1, row.size(), file_);
}

void LiveLinkCsvWriter::close() {
  if (!file_) return;
  const bool ok = std::fflush(file_) == 0 && !std::ferror(file_);
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  std::error_code ec;
  if (!ok || !closed) {
    fs::remove(temporary_, ec);
    throw Error(path_.string() + ": write failed (disk full?)");
  }
  fs::rename(temporary_, target_, ec);
  if (ec) {
    fs::remove(temporary_, ec);
    throw Error(path_.string() + ": cannot replace file: " + ec.message());
  }
}

}  // namespace facetrack
