#!/usr/bin/env python3
"""A live loop: tracks the face of a camera and animates an avatar, frame by frame, as a program
that drives an avatar would. Shows the camera with the landmarks and bars of a few coefficients;
Esc quits, c recalibrates the neutral face (someone else sat down).

    PYTHONPATH=build/python python3 examples/python/live_camera.py --camera 0 \\
        --avatar ../shared/avatars/ict-face/ict-face.glb

--video FILE reads a file as if it were the camera (and --no-window prints instead of showing).
"""

import argparse
import sys
import time

import cv2

import facetrack

BARS = ["jawOpen", "eyeBlink_L", "eyeBlink_R", "mouthSmile_L", "mouthSmile_R", "browInnerUp"]


def draw(bgr, tracked, coefficients, fps):
    if tracked.success:
        for x, y in tracked.landmarks:
            cv2.circle(bgr, (int(round(x)), int(round(y))), 2, (0, 255, 0), -1, cv2.LINE_AA)
    for k, name in enumerate(name for name in BARS if name in coefficients):
        y = 20 + 18 * k
        cv2.rectangle(bgr, (110, y - 10), (110 + int(100 * coefficients[name]), y), (0, 200, 255), -1)
        cv2.putText(bgr, name, (6, y), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
    status = f"{tracked.status.name} {tracked.confidence:.3f}  {fps:.0f} fps"
    cv2.putText(bgr, status, (6, bgr.shape[0] - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--camera", type=int, default=0, help="camera index (default 0)")
    source.add_argument("--video", help="read this file instead of a camera")
    parser.add_argument("--avatar", help="a .glb/.gltf avatar or OBJ folder to animate")
    parser.add_argument("--frames", type=int, default=0, help="stop after this many frames (0: never)")
    parser.add_argument("--no-window", action="store_true", help="print each frame's coefficients instead")
    args = parser.parse_args()

    capture = cv2.VideoCapture(args.video if args.video else args.camera)
    if not capture.isOpened():
        raise SystemExit(f"live_camera: cannot open {args.video or f'camera {args.camera}'}")
    try:
        tracker = facetrack.Tracker(facetrack.FaceModel.load())
        animator = facetrack.Animator(facetrack.Avatar.load(args.avatar)) if args.avatar else None
    except facetrack.Error as e:
        raise SystemExit(f"live_camera: {e}")
    window = not args.no_window
    start = time.monotonic()
    frames = 0
    while args.frames == 0 or frames < args.frames:
        ok, bgr = capture.read()
        if not ok:
            break
        # A camera's frames are stamped by the clock; a file's by its frame rate.
        stamp = frames / (capture.get(cv2.CAP_PROP_FPS) or 25.0) if args.video else time.monotonic() - start
        tracked = tracker.track(bgr)
        coefficients = animator.push(tracked, stamp) if animator else {}
        frames += 1
        fps = frames / max(time.monotonic() - start, 1e-9)
        if not window:
            shown = " ".join(f"{n}={coefficients[n]:.2f}" for n in BARS if n in coefficients)
            print(f"{frames - 1} {tracked.status.name} {tracked.confidence:.3f} {shown}")
            continue
        draw(bgr, tracked, coefficients, fps)
        cv2.imshow("facetrack", bgr)
        key = cv2.waitKey(1) & 0xFF
        if key == 27:
            break
        if key == ord("c") and animator:
            animator.recalibrate()
    if animator:
        print(f"animation: {animator.calibration_report}", file=sys.stderr)
    print(f"{frames} frames, {tracker.statistics.tracked} tracked, {fps if frames else 0:.0f} fps", file=sys.stderr)


if __name__ == "__main__":
    main()
