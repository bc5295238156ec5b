#pragma once
// The CSV that Epic's Live Link Face app records, which Unreal's LiveLinkFaceImporter plugin and
// the Blender and Maya Live Link Face add-ons import (docs/live.md cites the sources):
//   Timecode,BlendShapeCount,EyeBlinkLeft,...,TongueOut,HeadYaw,HeadPitch,HeadRoll,
//   LeftEyeYaw,LeftEyePitch,LeftEyeRoll,RightEyeYaw,RightEyePitch,RightEyeRoll
// 63 columns: the 52 ARKit blendshapes, capitalised, in the app's order, then the head and eye
// rotations. Each row: the Timecode "HH:MM:SS:FF.fff" (FF the frame at 60 frames per second,
// with its fraction; Unreal's importer reads FF.fff / 60, or in its newer versions FF.fff / the
// rate it infers, 60 once some FF exceeds 30), BlendShapeCount 61 (the app's value: 52 shapes
// and 9 rotations), then the values.
// Blendshapes the avatar does not have, or that it names otherwise, are 0; names match
// ARKit's case-insensitively. HeadYaw, HeadPitch and HeadRoll are radians of the head's rotation
// in the face's axes (live_face.hpp): yaw about +y (positive turns the face to its left), pitch
// about +x (positive looks down), roll about +z. The eye rotations are 0 (not solved).

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "facetrack/live/live_face.hpp"

namespace facetrack {

// The 52 ARKit blendshape names in the Live Link Face CSV's column order.
const std::array<const char*, 52>& live_link_face_blendshapes();

// The header line (without the line end): 63 columns.
std::string live_link_face_header();

// The Timecode of a time in seconds from the start (>= 0), "HH:MM:SS:FF.fff" at 60 fps.
std::string live_link_face_timecode(double seconds);

// (HeadYaw, HeadPitch, HeadRoll), radians, of a face-axes head rotation.
Eigen::Vector3d live_link_face_head_angles(const Eigen::Quaterniond& face_rotation);

// Writes the CSV row by row to a temporary file beside `path`, renamed onto it by close(), as
// TrackingCsvWriter does. `names`: the blendshapes in the order of LiveFace::values.
class LiveLinkCsvWriter {
 public:
  // Throws Error when the file cannot be created.
  LiveLinkCsvWriter(std::filesystem::path path, const std::vector<std::string>& names);
  ~LiveLinkCsvWriter();
  LiveLinkCsvWriter(const LiveLinkCsvWriter&) = delete;
  LiveLinkCsvWriter& operator=(const LiveLinkCsvWriter&) = delete;

  // One row for `face` at face.time (clamped at 0).
  void write(const LiveFace& face);
  // Throws Error when writing failed (disk full) or the rename fails.
  void close();
  // The Live Link column of each of `names` (-1: not an ARKit name).
  const std::vector<int>& columns() const { return columns_; }

 private:
  std::filesystem::path path_, target_, temporary_;
  std::vector<int> columns_;
  std::FILE* file_ = nullptr;
};

}  // namespace facetrack
