#!/usr/bin/env python3
"""Tracks a video, animates an avatar from it, and plots blendshape coefficients over time.

    PYTHONPATH=build/python python3 examples/python/track_video.py \\
        ../shared/video/talking-face.mp4 --avatar ../shared/avatars/ict-face/ict-face.glb \\
        --frames 240 --plot coefficients.png

The plot is drawn with matplotlib when it is installed, else with cv2 (python3-opencv).
"""

import argparse
import math
import sys
import time

import cv2
import numpy as np

import facetrack

DEFAULT_SHAPES = ["jawOpen", "eyeBlink_L", "eyeBlink_R", "mouthSmile_L", "browInnerUp"]
COLOURS = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75)]


def track(video, avatar_path, max_frames):
    """Per frame: (time, TrackedFrame, coefficients dict)."""
    capture = cv2.VideoCapture(str(video))
    if not capture.isOpened():
        raise SystemExit(f"{video}: cannot open the video")
    fps = capture.get(cv2.CAP_PROP_FPS) or 25.0
    model = facetrack.FaceModel.load()
    tracker = facetrack.Tracker(model)
    animator = facetrack.Animator(facetrack.Avatar.load(avatar_path)) if avatar_path else None
    frames = []
    start = time.monotonic()
    while max_frames == 0 or len(frames) < max_frames:
        ok, bgr = capture.read()
        if not ok:
            break
        t = len(frames) / fps
        tracked = tracker.track(bgr)
        frames.append((t, tracked, animator.push(tracked, t) if animator else {}))
    elapsed = time.monotonic() - start
    stats = tracker.statistics
    work = "decode, track and animate" if animator else "decode and track"
    print(f"{stats.frames} frames, {stats.tracked} tracked; {elapsed:.1f} s, "
          f"{stats.frames / max(elapsed, 1e-9):.0f} fps ({work})", file=sys.stderr)
    if animator:
        print(f"animation: {animator.calibration_report}", file=sys.stderr)
    return frames


def series(frames, shapes):
    """{label: values over the frames} (NaN where there is no face): coefficients, or without an
    avatar the head pose's yaw and pitch in degrees."""
    if shapes:
        return {name: [c.get(name, math.nan) for _, _, c in frames] for name in shapes}
    return {
        "yaw (deg)": [math.degrees(t.pose[1]) if t.success else math.nan for _, t, _ in frames],
        "pitch (deg)": [math.degrees(t.pose[0]) if t.success else math.nan for _, t, _ in frames],
    }


def plot_matplotlib(times, lines, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 4))
    for label, values in lines.items():
        ax.plot(times, values, label=label, linewidth=1)
    ax.set_xlabel("time (s)")
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def plot_cv2(times, lines, path, size=(1000, 400), margin=50):
    """The same plot drawn with cv2 lines, for machines without matplotlib."""
    width, height = size
    image = np.full((height, width, 3), 255, np.uint8)
    values = np.array([v for vs in lines.values() for v in vs], float)
    low, high = np.nanmin(values), np.nanmax(values)
    if not high > low:
        high = low + 1.0
    t_end = max(times[-1], 1e-9)

    def point(t, v):
        return (int(margin + (width - 2 * margin) * t / t_end),
                int(height - margin - (height - 2 * margin) * (v - low) / (high - low)))

    cv2.rectangle(image, (margin, margin), (width - margin, height - margin), (0, 0, 0), 1)
    for k, (label, vs) in enumerate(lines.items()):
        colour = COLOURS[k % len(COLOURS)][::-1]  # RGB to BGR
        for (t0, v0), (t1, v1) in zip(zip(times, vs), zip(times[1:], vs[1:])):
            if math.isfinite(v0) and math.isfinite(v1):
                cv2.line(image, point(t0, v0), point(t1, v1), colour, 1, cv2.LINE_AA)
        cv2.putText(image, label, (width - margin - 160, margin + 18 * (k + 1)), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    colour, 1, cv2.LINE_AA)
    cv2.putText(image, f"{low:.2f}", (4, height - margin), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    cv2.putText(image, f"{high:.2f}", (4, margin + 10), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    cv2.putText(image, f"time: 0 to {t_end:.1f} s", (margin, height - 15), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                (0, 0, 0), 1)
    if not cv2.imwrite(str(path), image):
        raise SystemExit(f"{path}: cannot write the plot")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("video", help="a video file (any format FFmpeg reads)")
    parser.add_argument("--avatar", help="a .glb/.gltf avatar or OBJ folder to animate (else the head pose is plotted)")
    parser.add_argument("--shapes", nargs="+", default=DEFAULT_SHAPES, help="blendshapes to plot")
    parser.add_argument("--frames", type=int, default=0, help="stop after this many frames (0: all)")
    parser.add_argument("--plot", default="coefficients.png", help="the plot's PNG")
    parser.add_argument("--no-matplotlib", action="store_true", help="draw the plot with cv2 even with matplotlib")
    args = parser.parse_args()
    try:
        frames = track(args.video, args.avatar, args.frames)
    except facetrack.Error as e:
        raise SystemExit(f"track_video: {e}")
    if not frames:
        raise SystemExit(f"{args.video}: no frames could be read")
    times = [t for t, _, _ in frames]
    lines = series(frames, args.shapes if args.avatar else None)
    try:
        if args.no_matplotlib:
            raise ImportError
        plot_matplotlib(times, lines, args.plot)
    except ImportError:
        plot_cv2(times, lines, args.plot)
    print(f"wrote {args.plot}", file=sys.stderr)


if __name__ == "__main__":
    main()
