"""What the Python tests share: where the shared data and the built tools are, running ft-track,
and reading its CSVs. ctest sets FACETRACK_SOURCE_DIR and FACETRACK_BIN_DIR (tests/python/
CMakeLists.txt); FACETRACK_DATA overrides ../shared as in the C++ tests."""

import csv
import os
import pathlib
import subprocess
import unittest

SOURCE_DIR = pathlib.Path(os.environ.get("FACETRACK_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BIN_DIR = pathlib.Path(os.environ.get("FACETRACK_BIN_DIR", SOURCE_DIR / "build" / "bin"))
DATA_DIR = pathlib.Path(os.environ.get("FACETRACK_DATA") or SOURCE_DIR / ".." / "shared")

# The clip of the video tests: the first frames of the demo video.
DEMO_VIDEO = DATA_DIR / "video" / "talking-face.mp4"
AVATAR = DATA_DIR / "avatars" / "ict-face" / "ict-face.glb"
CLIP_FRAMES = 100


def shared(relative):
    """The path of ../shared/<relative>; skips the test when it is not there."""
    path = DATA_DIR / relative
    if not path.exists():
        raise unittest.SkipTest(f"shared data not found at {path} (set FACETRACK_DATA)")
    return path


def tool(name):
    """The path of a built ft-* tool; skips the test without it (FACETRACK_BUILD_APPS=OFF)."""
    path = BIN_DIR / name
    if not path.exists():
        raise unittest.SkipTest(f"{path} not built")
    return path


def run_tool(name, *args):
    """Runs the built tool `name` with `args`; fails the test with its output unless it exits 0.
    Returns its standard error (the tools' progress and summary)."""
    result = subprocess.run([str(tool(name)), *map(str, args)], capture_output=True, text=True)
    if result.returncode != 0:
        raise AssertionError(f"{name} {' '.join(map(str, args))} exited {result.returncode}:\n{result.stderr}")
    return result.stderr


def run_ft_track(*args):
    """Runs ft-track with `args` (run_tool)."""
    return run_tool("ft-track", *args)


def _landmarks(row):
    return [(float(row[f"x_{i}"]), float(row[f"y_{i}"])) for i in range(68)]


def read_image_csv(path):
    """ft-track --images' CSV: {file: (success, confidence, 68 (x, y) or None)}."""
    with open(path, newline="") as f:
        return {
            row["file"]: (row["success"] == "1", float(row["confidence"] or 0),
                          _landmarks(row) if row["success"] == "1" else None)
            for row in csv.DictReader(f)
        }


def read_tracking_csv(path):
    """ft-track --video's CSV: one dict per frame with success, confidence, landmarks, pose
    (Rx, Ry, Rz, scale, Tx, Ty) and the coefficient columns by name."""
    fixed = {"frame", "timestamp", "success", "confidence"} | {f"{a}_{i}" for a in "xy" for i in range(68)}
    pose_columns = ["pose_Rx", "pose_Ry", "pose_Rz", "pose_scale", "pose_Tx", "pose_Ty"]
    frames = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            success = row["success"] == "1"
            frames.append({
                "frame": int(row["frame"]),
                "timestamp": float(row["timestamp"]),
                "success": success,
                "confidence": float(row["confidence"] or 0),
                "landmarks": _landmarks(row) if success else None,
                "pose": [float(row[c]) for c in pose_columns] if success else None,
                "coefficients": {k: float(v) for k, v in row.items()
                                 if k not in fixed and k not in pose_columns and v != ""},
            })
    return frames
