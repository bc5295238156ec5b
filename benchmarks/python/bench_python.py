#!/usr/bin/env python3
"""Issue 19's bar for the Python bindings, on any photos and clip: what the bindings give for
input read with cv2, against the built ft-track on the same files.

    PYTHONPATH=build/python python3 benchmarks/python/bench_python.py \\
        --photos PHOTO... --video CLIP.mp4 [--avatar ../shared/avatars/ict-face/ict-face.glb]

Prints, and exits 1 when a bar is missed:
  - photos: ImageAligner.align against ft-track --images, every photo within 0.05 px;
  - video: Tracker.track against ft-track --video's CSV, >= 99% of the frames within 0.05 px
    (a frame lost by both counts as equal);
  - animation: Animator.push returns a finite jawOpen for >= 95% of the frames.
"""

import argparse
import csv
import math
import pathlib
import subprocess
import sys
import tempfile

import cv2
import numpy as np

import facetrack

TOLERANCE_PX = 0.05
VIDEO_SHARE = 0.99
JAW_OPEN_SHARE = 0.95


def ft_track(binary, *args):
    result = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
    if result.returncode != 0:
        raise SystemExit(f"bench_python: ft-track {' '.join(map(str, args))} failed:\n{result.stderr}")


def csv_landmarks(path, key):
    """{row[key]: (68, 2) array, or None without a face} of an ft-track CSV."""
    with open(path, newline="") as f:
        return {
            row[key]: np.array([[float(row[f"x_{i}"]), float(row[f"y_{i}"])] for i in range(68)])
            if row["success"] == "1" else None
            for row in csv.DictReader(f)
        }


def difference(got, expected):
    """The largest coordinate difference in pixels; 0 when both have no face, inf when one has."""
    if got is None or expected is None:
        return 0.0 if got is None and expected is None else math.inf
    return float(np.abs(got - expected).max())


def photos_bar(model, photos, binary, tmp):
    listing = tmp / "photos.txt"
    listing.write_text("".join(f"{p}\n" for p in photos))
    ft_track(binary, "--images", listing, "--csv", tmp / "photos.csv")
    expected = csv_landmarks(tmp / "photos.csv", "file")
    aligner = facetrack.ImageAligner(model)
    differences = []
    for photo in photos:
        image = cv2.imread(str(photo))
        if image is None:
            raise SystemExit(f"bench_python: {photo}: cv2 cannot read it")
        differences.append(difference(aligner.align(image).landmarks, expected[str(photo)]))
    within = sum(d <= TOLERANCE_PX for d in differences)
    print(f"photos: {within} of {len(photos)} within {TOLERANCE_PX} px of ft-track --images "
          f"(largest difference {max(differences):.2g} px)")
    return within == len(photos)


def video_bar(model, video, avatar_path, binary, tmp):
    ft_track(binary, "--video", video, "--csv", tmp / "video.csv")
    expected = csv_landmarks(tmp / "video.csv", "frame")
    capture = cv2.VideoCapture(str(video))
    fps = capture.get(cv2.CAP_PROP_FPS) or 25.0
    tracker = facetrack.Tracker(model)
    animator = facetrack.Animator(facetrack.Avatar.load(avatar_path)) if avatar_path else None
    differences, jaw_open = [], 0
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        index = len(differences)
        tracked = tracker.track(frame)
        differences.append(difference(tracked.landmarks, expected.get(str(index), math.inf)))
        if animator and math.isfinite(animator.push(tracked, index / fps).get("jawOpen", math.nan)):
            jaw_open += 1
    frames = len(differences)
    if frames != len(expected):
        print(f"video: cv2 read {frames} frames, ft-track {len(expected)}")
    within = sum(d <= TOLERANCE_PX for d in differences)
    finite = [d for d in differences if math.isfinite(d)]
    print(f"video: {within} of {frames} frames ({100.0 * within / max(frames, 1):.2f}%) within {TOLERANCE_PX} px of "
          f"ft-track --video (largest difference {max(finite, default=0.0):.2g} px; "
          f"{sum(not math.isfinite(d) for d in differences)} frames with a face in one only)")
    passed = frames == len(expected) and within >= VIDEO_SHARE * frames
    if animator:
        print(f"animation: jawOpen on {jaw_open} of {frames} frames ({100.0 * jaw_open / max(frames, 1):.2f}%)")
        passed = passed and jaw_open >= JAW_OPEN_SHARE * frames
    return passed


def main():
    root = pathlib.Path(__file__).resolve().parents[2]
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--photos", nargs="*", default=[], help="photos to align")
    parser.add_argument("--video", help="a clip to track")
    parser.add_argument("--avatar", help="an avatar to animate from the clip (the jawOpen bar)")
    parser.add_argument("--ft-track", default=root / "build" / "bin" / "ft-track", help="the built ft-track")
    args = parser.parse_args()
    if not args.photos and not args.video:
        parser.error("give --photos, --video or both")
    model = facetrack.FaceModel.load()
    passed = True
    with tempfile.TemporaryDirectory() as tmp:
        if args.photos:
            passed &= photos_bar(model, [pathlib.Path(p).resolve() for p in args.photos], args.ft_track,
                                 pathlib.Path(tmp))
        if args.video:
            passed &= video_bar(model, args.video, args.avatar, args.ft_track, pathlib.Path(tmp))
    print("bar met" if passed else "bar missed")
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
