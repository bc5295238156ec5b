#!/usr/bin/env python3
"""Tracker validation: what each confidence threshold keeps of good fits and of fits on no face.

Each labelled photo becomes a moving clip (bench_moving_photos.py's) of 20 frames, tracked by a
Tracker that never gives up (min_confidence 0), so every frame has a fit and its confidence; each
frame's NME says whether the fit is good (within 8%). Then the face is taken away (its landmarks'
box, grown, inpainted) and the same tracker runs 5 more frames: the confidence its fits reach on
no face. Prints, for each threshold, the share of the good fits it keeps, of the bad fits, and of
the fits on no face (false tracking):

    PYTHONPATH=build/python python3 benchmarks/python/bench_tracker_validation.py [--count 200] [--model M]
"""
import argparse
import pathlib
import sys

import cv2
import numpy as np

import facetrack

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bench_moving_photos import (  # noqa: E402
    WITHIN, add_photo_arguments, load_photos, moving_clip, nme, photo_path, read_pts)


def without_the_face(frame, landmarks):
    x0, y0 = landmarks.min(0)
    x1, y1 = landmarks.max(0)
    w, h = x1 - x0, y1 - y0
    mask = np.zeros(frame.shape, np.uint8)
    cv2.rectangle(mask, (int(x0 - 0.4 * w), int(y0 - 0.6 * h)), (int(x1 + 0.4 * w), int(y1 + 0.3 * h)), 255, -1)
    return cv2.inpaint(frame, mask, 5, cv2.INPAINT_TELEA)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_photo_arguments(parser, count=200)
    args = parser.parse_args()

    root, names, model = load_photos(args)
    options = facetrack.TrackerOptions()
    options.min_confidence = 0.0
    face_confidence, face_error, empty_confidence = [], [], []
    for index, name in enumerate(names):
        image = cv2.imread(str(photo_path(root, name)), cv2.IMREAD_GRAYSCALE)
        truth = read_pts(root / (name + ".pts"))
        tracker = facetrack.Tracker(model, options)
        for frame, moved in moving_clip(image, truth, 20, seed=index):
            tracked = tracker.track(frame)
            if tracked.success:
                face_confidence.append(tracked.confidence)
                face_error.append(nme(np.asarray(tracked.landmarks), moved))
        empty = without_the_face(frame, moved)
        for _ in range(5):
            tracked = tracker.track(empty)
            empty_confidence.append(tracked.confidence if tracked.success else -1.0)
    face_confidence, face_error, empty_confidence = map(np.array, (face_confidence, face_error, empty_confidence))
    good = face_error <= WITHIN
    print(f"bench_tracker_validation: {len(names)} clips, {len(face_confidence)} frames with a fit "
          f"({np.count_nonzero(good)} within {100 * WITHIN:.0f}%), {len(empty_confidence)} frames without the face")
    for threshold in (0.005, 0.0075, 0.01, 0.0125, 0.015, 0.02):
        print(f"  min_confidence {threshold:<6}: good fits kept {100 * np.mean(face_confidence[good] >= threshold):5.1f}%"
              f"  bad fits kept {100 * np.mean(face_confidence[~good] >= threshold):5.1f}%"
              f"  fits on no face kept {100 * np.mean(empty_confidence >= threshold):5.1f}%")


if __name__ == "__main__":
    sys.exit(main())
