#!/usr/bin/env python3
"""Moving-photo videos: the tracker on clips whose truth is known, made from labelled photos.

Each photo becomes a clip of --frames frames in which the image moves smoothly (translation of
5-15 px, roll of 3-10 degrees and a scale change of 3-10%, each a sinusoid with a random phase
per photo, seeded by its index), as a head moves in front of a still camera. Every clip is
tracked by a fresh Tracker; each frame's landmarks are compared with the photo's .pts moved the
same way (mean point error over the outer-eye-corner distance, NME). A frame without a face
counts as a failure. This is the kind of held-out video issue 18's bar names (>= 95% of frames
within 8%); here on our dev split, or on any list of labelled photos.

    PYTHONPATH=build/python python3 benchmarks/python/bench_moving_photos.py \\
        [--data ../shared] [--list data/300w-train-dev.txt] [--count 60] [--frames 60] \\
        [--model models/face68.ftm] [--cuts] [--min-confidence C] [--own-texture-weight B]
        [--own-texture-update A] [--tracking-rigid-iterations N] [--tracking-texture-weight W]
        [--tracking-texture-modes M] [--max-roll D] [--occlude F]

With --occlude F a still wall hides the lower face in every frame (the face moves behind it):
the tracker has to keep the face from what it sees, and its hidden points are still measured.

With --cuts one tracker plays all the clips one after another, with hard cuts between them (the
held-out video of issue 18 cuts between photos): a cut must not leave the tracker on the last
face's fit or template.

Prints one line: clips, frames, frames without a face, the share within 8%, the mean and median
NME of the tracked frames.
"""

import argparse
import math
import os
import pathlib
import sys

import cv2
import numpy as np

import facetrack

WITHIN = 0.08


def read_pts(path):
    """The 68 points of an iBUG .pts file as 0-based pixel centres, the tracker's convention (the file's
    coordinates are 1-based, ../shared/data/README.md; facetrack::read_pts subtracts 1 as well)."""
    lines = pathlib.Path(path).read_text().splitlines()
    start = next(k for k, line in enumerate(lines) if line.strip() == "{")
    return np.array([[float(v) for v in line.split()] for line in lines[start + 1:start + 69]]) - 1.0


def photo_path(root, name):
    for candidate in sorted(root.glob(name + ".*")):
        if candidate.suffix.lower() in (".jpg", ".jpeg", ".png"):
            return candidate
    raise SystemExit(f"{pathlib.Path(sys.argv[0]).stem}: {root / name}: no .jpg or .png beside the .pts")


def moving_clip(image, truth, frames, seed, max_roll=10.0):
    """(frame, moved truth) for each frame of the photo's clip (roll up to max_roll degrees)."""
    rng = np.random.default_rng(seed)
    height, width = image.shape[:2]
    centre = truth.mean(axis=0)
    shift = rng.uniform(5.0, 15.0, 2)
    roll = rng.uniform(3.0, max(3.0, max_roll))
    scale = rng.uniform(0.03, 0.1)
    phase = rng.uniform(0.0, 2.0 * math.pi, 4)
    for t in range(frames):
        a = 2.0 * math.pi * t / frames
        m = cv2.getRotationMatrix2D((float(centre[0]), float(centre[1])), roll * math.sin(a + phase[2]),
                                    1.0 + scale * math.sin(a + phase[3]))
        m[:, 2] += (shift[0] * math.sin(a + phase[0]), shift[1] * math.sin(2.0 * a + phase[1]))
        yield cv2.warpAffine(image, m, (width, height), borderMode=cv2.BORDER_REPLICATE), truth @ m[:, :2].T + m[:, 2]


def occlude_below(frame, top, seed):
    """The frame with a wall in front of the face: everything below row `top` hidden by a flat grey
    surface with a little texture (as a desk, a wall or a hand would hide a chin)."""
    rng = np.random.default_rng(seed)
    out = frame.copy()
    row = int(round(top))
    if row < out.shape[0]:
        wall = rng.normal(rng.uniform(60.0, 200.0), 6.0, out[row:].shape)
        out[row:] = np.clip(wall, 0, 255).astype(out.dtype)
    return out


def wall_top(truth, fraction):
    """The row that hides `fraction` of the way from the chin (point 8) up to the nose's base (33)."""
    return truth[8, 1] - fraction * (truth[8, 1] - truth[33, 1])


def nme(shape, truth):
    return np.linalg.norm(shape - truth, axis=1).mean() / np.linalg.norm(truth[36] - truth[45])


def add_photo_arguments(parser, count):
    """The labelled photos and the model, as every moving-photo benchmark takes them."""
    parser.add_argument("--data", default=os.environ.get("FACETRACK_DATA", "../shared"), help="the shared data root")
    parser.add_argument("--list", default="data/300w-train-dev.txt", help="photo names, relative to --data")
    parser.add_argument("--images", default="data/300w-train", help="the photos' folder, relative to --data")
    parser.add_argument("--count", type=int, default=count, help="clips (the list's first photos)")
    parser.add_argument("--model", default=None, help="model file (default: the shipped one)")


def load_photos(args):
    """(the photos' folder, their names, the model) from add_photo_arguments' arguments."""
    data = pathlib.Path(args.data)
    names = [line.strip() for line in (data / args.list).read_text().splitlines() if line.strip()][:args.count]
    model = facetrack.FaceModel.load(args.model) if args.model else facetrack.FaceModel.load()
    return data / args.images, names, model


def tracker_options(args):
    """The library's TrackerOptions with the options given on the command line."""
    options = facetrack.TrackerOptions()
    for name in ("min_confidence", "own_texture_weight", "own_texture_update"):
        if getattr(args, name) is not None:
            setattr(options, name, getattr(args, name))
    fit = options.tracking_fit
    for name in ("rigid_iterations", "texture_weight", "texture_modes"):
        if getattr(args, "tracking_" + name) is not None:
            setattr(fit, name, getattr(args, "tracking_" + name))
    options.tracking_fit = fit
    if getattr(args, "no_fine_texture_step", False):
        step = options.detection_fine_texture_step
        step.enabled = False
        options.detection_fine_texture_step = step
    if getattr(args, "no_response_map_step", False):
        maps = options.detection_response_map_step
        maps.enabled = False
        options.detection_response_map_step = maps
    return options


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_photo_arguments(parser, count=60)
    parser.add_argument("--frames", type=int, default=60, help="frames per clip")
    parser.add_argument("--min-confidence", type=float, default=None,
                        help="TrackerOptions.min_confidence (default: the library's)")
    parser.add_argument("--tracking-rigid-iterations", type=int, default=None,
                        help="pose-only steps of the tracking fit (default: the tracker's)")
    parser.add_argument("--own-texture-weight", type=float, default=None,
                        help="TrackerOptions.own_texture_weight (default: the library's)")
    parser.add_argument("--tracking-texture-weight", type=float, default=None,
                        help="the tracking fit's texture weight (default: the tracker's)")
    parser.add_argument("--tracking-texture-modes", type=int, default=None,
                        help="appearance modes projected out of the tracking fit's texture term (default: the tracker's)")
    parser.add_argument("--own-texture-update", type=float, default=None,
                        help="TrackerOptions.own_texture_update (default: the library's)")
    parser.add_argument("--max-roll", type=float, default=10.0,
                        help="the clips roll up to this many degrees (at least 3)")
    parser.add_argument("--occlude", type=float, default=0.0,
                        help="a still wall hides the face below this fraction of the way from the chin up to the "
                             "nose's base, in every frame (0: none; 0.5 hides the chin and the lower lip)")
    parser.add_argument("--no-fine-texture-step", action="store_true",
                        help="end the fits after a detection without the model's fine texture step")
    parser.add_argument("--no-response-map-step", action="store_true",
                        help="end the fits after a detection without the model's response maps' regressor")
    parser.add_argument("--cuts", action="store_true",
                        help="one tracker for all clips, played one after another with hard cuts between them")
    args = parser.parse_args()

    root, names, model = load_photos(args)
    options = tracker_options(args)

    errors = []
    tracker = facetrack.Tracker(model, options)
    for index, name in enumerate(names):
        image = cv2.imread(str(photo_path(root, name)), cv2.IMREAD_GRAYSCALE)
        truth = read_pts(root / (name + ".pts"))
        if not args.cuts:
            tracker = facetrack.Tracker(model, options)
        top = wall_top(truth, args.occlude)
        for frame, moved in moving_clip(image, truth, args.frames, seed=index, max_roll=args.max_roll):
            if args.occlude > 0.0:
                frame = occlude_below(frame, top, seed=index)
            tracked = tracker.track(frame)
            errors.append(nme(np.asarray(tracked.landmarks), moved) if tracked.success else math.inf)
    errors = np.array(errors)
    found = np.isfinite(errors)
    print(f"bench_moving_photos: {len(names)} clips, {len(errors)} frames, {np.count_nonzero(~found)} without a face, "
          f"{100.0 * np.mean(errors <= WITHIN):.2f}% within {100 * WITHIN:.0f}%, tracked NME mean "
          f"{100.0 * errors[found].mean():.3f}% median {100.0 * np.median(errors[found]):.3f}%")


if __name__ == "__main__":
    sys.exit(main())
