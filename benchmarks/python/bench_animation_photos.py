#!/usr/bin/env python3
"""Animation on other people: expressive clips of labelled photos, with known coefficients.

The demo video is one person; issue 15's held-out clips are webcam footage of others. This makes
such footage from the labelled photos of other people (the dev split by default, unseen by a
model trained on the fit split). Each near-frontal photo with a closed mouth and open eyes
becomes a clip in which the face makes expressions whose coefficients are known:

- a script of events per clip (seeded): jaw openings, talking (the jaw opening and closing a few
  times a second), smiles, brow raises and blinks, with neutral stretches between them
  (--talkative: a short neutral start, short gaps and mostly talking, which leaves the
  calibration few neutral frames);
- each frame's landmarks are the photo's own moved by the avatar's landmark displacements for
  that frame's coefficients, mapped onto the photo's face by the similarity that best takes the
  avatar's frontal landmarks onto the photo's (so the displacement is the avatar's expression at
  this face's size and roll); with --style V (0.3 by default) each person's expression strays from
  the avatar's: the scripted shape scaled by 1 +- V (the sides apart) and mixed with up to V of
  its neighbours (a smile with a stretch, a cheek squint and dimples; a jaw opening with the lower
  lip pulled down and a funnel; a blink with a squint), while the truth stays the scripted
  coefficient;
- the photo is warped piecewise-affinely (a triangulation of the 68 points and a fixed ring
  around the face) onto those landmarks, the open mouth filled dark;
- the head turns (--max-yaw, --max-pitch; sinusoids): the avatar's landmarks rotated in 3D about
  the head's middle and projected, so the photo's landmarks move as a turning head's would (the
  texture moves with them: no occlusion of the far side);
- then moved as a head moves before a still camera (roll, scale, translation; sinusoids), scaled
  to --iod pixels between the outer eye corners (the held-out webcam clips have about 64) in a
  --width x --height frame, given sensor noise and compressed by x264 (--crf).

Every clip is tracked and animated as a user would: `ft-track --video clip.mp4 --avatar A --csv
out.csv` (the default offline calibration). Then, per clip and over all clips:

- r_jaw, r_smile, r_blink, r_brows: Pearson r of the estimated coefficient against the true one
  over the tracked frames (smile, blink: the mean of left and right; brows: the mean of
  browInnerUp and both browOuterUp, as the script raises them together);
- still: the mean estimated coefficient of the shapes that are 0 in the whole clip and not mixed
  in by --style (false activity), and MAE over every shape but eyeLook* and mouthClose (the mixed-in
  neighbours counted as 0);
- rare, clash, asym, busy as `bench_animation_video` defines them (spurious activity);
- the landmark NME of the tracked frames against the moved truth (outer eye corner distance),
  the share of frames tracked, and r_lids, r_lips, r_brow_height: Pearson r of the tracked lid
  and inner-lip openings and of the brows' height over the eyes against the true ones (whether the
  tracker or the retargeter loses an expression); gain_lids and gain_lips: the least-squares
  slope of the tracked opening on the true one (1: the tracker opens them as far as the face
  does; r says whether it follows them, the gain how far).

    PYTHONPATH=build/python python3 benchmarks/python/bench_animation_photos.py \\
        [--data ../shared] [--list data/300w-train-dev.txt] [--count 20] [--seconds 12] \\
        [--iod 64] [--noise 5] [--crf 28] [--style 0.3] [--max-yaw 15] [--max-pitch 8] [--model M] [--ft-track build/bin/ft-track] \\
        [--work DIR] [--jobs 2] [--mirror] [--seed 1] [-- extra ft-track options]

Needs ffmpeg (x264). The clips and CSVs stay in --work (a temporary folder by default, removed).
With --work DIR --retarget-only, the landmarks tracked there by an earlier run are animated again
by ft-retarget with the extra options (its option names), without rendering or tracking.
"""

import argparse
import concurrent.futures
import csv
import math
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import warnings

import cv2
import numpy as np

import facetrack

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bench_moving_photos import photo_path, read_pts  # noqa: E402  (the .pts in the tracker's pixel convention)

FPS = 30.0
# The groups the script drives, and the coefficients each event sets.
SMILE = ("mouthSmileLeft", "mouthSmileRight")
BLINK = ("eyeBlinkLeft", "eyeBlinkRight")
BROWS = ("browInnerUp", "browOuterUpLeft", "browOuterUpRight")
RARE = ("cheekPuff", "jawForward", "mouthShrugLower", "noseSneerLeft", "noseSneerRight")
NOT_SCORED = ("eyeLook", "mouthClose")  # shapes the retargeter leaves out by default
INNER_LIPS = list(range(60, 68))


# --- photos ---------------------------------------------------------------------------------

def outer_iod(points):
    return float(np.linalg.norm(points[36] - points[45]))


def suitable(points, min_iod):
    """A near-frontal face, mouth closed, eyes open, large enough to be scaled down."""
    iod = outer_iod(points)
    if iod < min_iod:
        return False
    left, right = np.linalg.norm(points[30] - points[36]), np.linalg.norm(points[30] - points[45])
    if not 0.8 < left / right < 1.25:  # the nose tip about midway: yaw under ~15 degrees
        return False
    lip_gap = np.mean([np.linalg.norm(points[a] - points[b]) for a, b in ((61, 67), (62, 66), (63, 65))])
    if lip_gap > 0.03 * iod:
        return False
    lids = np.mean([np.linalg.norm(points[a] - points[b]) for a, b in ((37, 41), (38, 40), (43, 47), (44, 46))])
    return lids > 0.07 * iod


# --- the expression script -------------------------------------------------------------------

def envelope(frames, start, length):
    """A raised cosine from start over length frames (0 outside)."""
    t = (np.arange(frames) - start) / max(length, 1)
    inside = (t >= 0) & (t <= 1)
    return np.where(inside, 0.5 - 0.5 * np.cos(2 * math.pi * np.clip(t, 0, 1)), 0.0)


def expression_script(names, frames, rng, talkative=False):
    """Truth coefficients (frames x shapes): events with neutral stretches between, blinks on top.
    Talkative: a short neutral start and the events nearly back to back, talking twice as often (a
    user who never sits still, so the calibration finds few neutral frames)."""
    column = {n: j for j, n in enumerate(names)}
    truth = np.zeros((frames, len(names)))
    t = int((0.3 if talkative else 1.5) * FPS)  # a neutral start, as a user sits down
    gap = (0.1, 0.4) if talkative else (0.7, 1.6)
    kinds = ["jaw", "talk", "smile", "brows"] + (["talk"] * 4 if talkative else [])
    while True:
        kind = kinds[rng.integers(len(kinds))]
        length = int(rng.uniform(0.8, 2.0) * FPS)
        if t + length >= frames:
            break
        shape = envelope(frames, t, length)
        if kind == "jaw":
            truth[:, column["jawOpen"]] += rng.uniform(0.25, 0.7) * shape
        elif kind == "talk":
            syllables = 0.5 - 0.5 * np.cos(2 * math.pi * rng.uniform(3.0, 5.0) * (np.arange(frames) - t) / FPS)
            truth[:, column["jawOpen"]] += rng.uniform(0.15, 0.4) * np.sqrt(shape) * syllables
        elif kind == "smile":
            level = rng.uniform(0.4, 0.9)
            for n in SMILE:
                truth[:, column[n]] += level * np.sqrt(shape)
        else:
            level = rng.uniform(0.4, 0.9)
            for n in BROWS:
                truth[:, column[n]] += level * np.sqrt(shape)
        t += length + int(rng.uniform(*gap) * FPS)  # neutral between events
    t = int(rng.uniform(0.5, 2.5) * FPS)
    while t + 8 < frames:  # blinks every 2-4 s, 0.2-0.3 s long
        blink = envelope(frames, t, int(rng.uniform(6, 9)))
        for n in BLINK:
            truth[:, column[n]] = np.maximum(truth[:, column[n]], blink)
        t += int(rng.uniform(2.0, 4.0) * FPS)
    return np.clip(truth, 0.0, 1.0)


# Each person makes an expression their own way: with --style V the landmarks move by a mix of
# the scripted shape and its neighbours, the left and right sides scaled apart. The truth stays the
# scripted coefficient (what a user means), the neighbours are what the retargeter has to see past.
NEIGHBOURS = {
    "jawOpen": ("mouthLowerDownLeft", "mouthLowerDownRight", "mouthFunnel"),
    "mouthSmileLeft": ("mouthStretchLeft", "cheekSquintLeft", "mouthDimpleLeft"),
    "mouthSmileRight": ("mouthStretchRight", "cheekSquintRight", "mouthDimpleRight"),
    "eyeBlinkLeft": ("eyeSquintLeft",),
    "eyeBlinkRight": ("eyeSquintRight",),
    "browInnerUp": (),
    "browOuterUpLeft": (),
    "browOuterUpRight": (),
}


def expression_style(names, variation, rng):
    """The shapes x shapes matrix taking the scripted coefficients to the rendered ones, and the
    shapes it mixes in (not counted as still: they do move the face)."""
    column = {n: j for j, n in enumerate(names)}
    style = np.eye(len(names))
    mixed = set()
    if variation <= 0:
        return style, mixed
    lean = rng.uniform(-0.5, 0.5) * variation  # one side of the face moves more than the other
    for shape, neighbours in NEIGHBOURS.items():
        j = column[shape]
        side = lean if shape.endswith("Left") else -lean if shape.endswith("Right") else 0.0
        style[j, j] = rng.uniform(1 - variation, 1 + variation) + side
        for n in neighbours:
            style[column[n], j] = rng.uniform(0, variation)
            mixed.add(column[n])
    return style, mixed


# --- rendering -------------------------------------------------------------------------------

def umeyama_2d(source, target):
    """The similarity (2 x 2 linear part, translation) taking source points onto target points."""
    ms, mt = source.mean(0), target.mean(0)
    s, t = source - ms, target - mt
    u, sigma, vt = np.linalg.svd(t.T @ s)
    d = np.diag([1.0, np.sign(np.linalg.det(u @ vt))])
    rotation = u @ d @ vt
    scale = np.trace(np.diag(sigma) @ d) / np.sum(s * s)
    linear = scale * rotation
    return linear, mt - linear @ ms


class ExpressionWarp:
    """Warps one photo crop onto moved landmarks: a fixed triangulation of the 68 points, a ring
    around the face and the crop's border, mapped back triangle by triangle into one remap."""

    def __init__(self, crop, points):
        self.crop = crop
        h, w = crop.shape[:2]
        centre = points.mean(0)
        half = 0.5 * (points.max(0) - points.min(0))
        angles = np.linspace(0, 2 * math.pi, 20, endpoint=False)
        ring = centre + 1.6 * np.c_[half[0] * np.cos(angles), half[1] * np.sin(angles)]
        ring = np.clip(ring, 1, [w - 2, h - 2])
        border = np.array([[0, 0], [w / 2, 0], [w - 1, 0], [w - 1, h / 2], [w - 1, h - 1], [w / 2, h - 1],
                           [0, h - 1], [0, h / 2]], dtype=float)
        self.fixed = np.vstack([ring, border])
        self.points = np.vstack([points, self.fixed])
        self.triangles = self._triangulate(w, h)
        self.grid_x, self.grid_y = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))

    def _triangulate(self, w, h):
        subdiv = cv2.Subdiv2D((-1, -1, w + 2, h + 2))
        for p in self.points:
            subdiv.insert((float(p[0]), float(p[1])))
        index = {}
        for k, p in enumerate(self.points):
            index[(round(float(p[0]), 3), round(float(p[1]), 3))] = k
        triangles = []
        for t in subdiv.getTriangleList():
            corners = [index.get((round(float(t[2 * i]), 3), round(float(t[2 * i + 1]), 3))) for i in range(3)]
            if None not in corners:
                triangles.append(corners)
        return np.array(triangles)

    def warp(self, moved):
        """The crop with its 68 points moved to `moved` (the ring and border stay)."""
        target = np.vstack([moved, self.fixed])
        map_x, map_y = self.grid_x.copy(), self.grid_y.copy()
        h, w = map_x.shape
        for tri in self.triangles:
            if np.all(tri >= 68) or np.allclose(target[tri], self.points[tri]):
                continue
            dst, src = target[tri].astype(np.float32), self.points[tri].astype(np.float32)
            area = np.cross(dst[1] - dst[0], dst[2] - dst[0])
            if abs(area) < 0.5:
                continue
            x0, y0 = np.maximum(np.floor(dst.min(0)).astype(int), 0)
            x1, y1 = np.minimum(np.ceil(dst.max(0)).astype(int) + 1, [w, h])
            if x1 <= x0 or y1 <= y0:
                continue
            mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
            cv2.fillConvexPoly(mask, np.round(dst - [x0, y0]).astype(np.int32), 1)
            back = cv2.getAffineTransform(dst, src)  # target pixel -> source pixel
            gx, gy = self.grid_x[y0:y1, x0:x1], self.grid_y[y0:y1, x0:x1]
            sx = back[0, 0] * gx + back[0, 1] * gy + back[0, 2]
            sy = back[1, 0] * gx + back[1, 1] * gy + back[1, 2]
            inside = mask.astype(bool)
            map_x[y0:y1, x0:x1][inside] = sx[inside]
            map_y[y0:y1, x0:x1][inside] = sy[inside]
        image = cv2.remap(self.crop, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        return fill_open_mouth(image, moved, self.points[:68])


def fill_open_mouth(image, moved, rest):
    """The inner lips' polygon, where it opened beyond the photo's, is the dark inside of a mouth."""
    gap = lambda p: np.mean([np.linalg.norm(p[a] - p[b]) for a, b in ((61, 67), (62, 66), (63, 65))])
    if gap(moved) < gap(rest) + 0.5:
        return image
    mask = np.zeros(image.shape[:2], np.float32)
    cv2.fillPoly(mask, [np.round(moved[INNER_LIPS]).astype(np.int32)], 1.0)
    mask = cv2.GaussianBlur(mask, (0, 0), 0.8)[..., None]
    inside = np.array([38, 30, 52], np.float32)  # a dark red-brown, BGR
    return (image * (1 - mask) + inside * mask).astype(np.uint8)


def head_motion(frames, rng, width, height, iod_scale, centre):
    """Per frame, the 2 x 3 map from crop pixels to frame pixels: roll, scale and translation as
    sinusoids about the frame's centre (a head moving before a still camera)."""
    t = np.arange(frames) / FPS
    phase = rng.uniform(0, 2 * math.pi, 4)
    period = rng.uniform(4.0, 8.0, 4)
    roll = rng.uniform(3, 8) * np.sin(2 * math.pi * t / period[0] + phase[0])
    scale = iod_scale * (1 + rng.uniform(0.03, 0.08) * np.sin(2 * math.pi * t / period[1] + phase[1]))
    dx = rng.uniform(5, 15) * np.sin(2 * math.pi * t / period[2] + phase[2])
    dy = rng.uniform(3, 10) * np.sin(2 * math.pi * t / period[3] + phase[3])
    maps = []
    for k in range(frames):
        m = cv2.getRotationMatrix2D((float(centre[0]), float(centre[1])), float(roll[k]), float(scale[k]))
        m[:, 2] += [width / 2 + dx[k] - centre[0], height / 2 + dy[k] - centre[1]]
        maps.append(m)
    return maps


def head_turns(frames, rng, max_yaw, max_pitch):
    """Per frame, the rotation (yaw, then pitch; sinusoids) the head turns by, in the avatar's axes.
    The warp moves the face's texture with its landmarks, so a turn shows as the near side growing
    and the far side shrinking, without the far side's occlusion."""
    t = np.arange(frames) / FPS
    phase = rng.uniform(0, 2 * math.pi, 2)
    period = rng.uniform(3.0, 7.0, 2)
    yaw = np.radians(max_yaw) * np.sin(2 * math.pi * t / period[0] + phase[0])
    pitch = np.radians(max_pitch) * np.sin(2 * math.pi * t / period[1] + phase[1])
    turns = []
    for y, p in zip(yaw, pitch):
        about_y = np.array([[math.cos(y), 0, math.sin(y)], [0, 1, 0], [-math.sin(y), 0, math.cos(y)]])
        about_x = np.array([[1, 0, 0], [0, math.cos(p), -math.sin(p)], [0, math.sin(p), math.cos(p)]])
        turns.append(about_x @ about_y)
    return turns


def face_crop(image, points, work_iod):
    """The face and its surroundings, scaled so the outer eye corners are work_iod apart."""
    scale = work_iod / outer_iod(points)
    lo, hi = points.min(0), points.max(0)
    size = 1.4 * (hi - lo).max()
    centre = 0.5 * (lo + hi)
    x0, y0 = centre - size
    m = np.array([[scale, 0, -scale * x0], [0, scale, -scale * y0]])
    side = int(round(2 * size * scale))
    crop = cv2.warpAffine(image, m, (side, side), flags=cv2.INTER_AREA, borderMode=cv2.BORDER_REPLICATE)
    return crop, points * scale + m[:, 2]


def render_clip(job):
    """Writes the clip (x264), returns the moved truth landmarks (frames x 68 x 2)."""
    a = job["args"]
    rng = np.random.default_rng(job["seed"])
    image = cv2.imread(str(job["photo"]), cv2.IMREAD_COLOR)
    if image is None:
        raise SystemExit(f"bench_animation_photos: {job['photo']}: cannot be read as an image")
    points = job["points"]
    if a.mirror:
        image = image[:, ::-1].copy()
        points = mirror_points(points, image.shape[1])
    work_iod = 2.0 * a.iod  # warp at twice the output's size, then scale down
    crop, crop_points = face_crop(image, points, work_iod)
    warp = ExpressionWarp(crop, crop_points)
    linear, _ = umeyama_2d(job["avatar_rest"][:, :2] * [1, -1], crop_points)
    truth = job["truth"]
    frames = truth.shape[0]
    motion = head_motion(frames, rng, a.width, a.height, a.iod / work_iod, crop_points.mean(0))
    turns = head_turns(frames, rng, a.max_yaw, a.max_pitch)
    rest = job["avatar_rest"]
    pivot = rest.mean(0) - [0.0, 0.0, 0.5 * outer_iod(rest)]  # about the head's middle, behind the face
    encoder = subprocess.Popen(
        ["ffmpeg", "-v", "error", "-y", "-f", "rawvideo", "-pix_fmt", "bgr24", "-s", f"{a.width}x{a.height}",
         "-r", str(FPS), "-i", "-", "-c:v", "libx264", "-crf", str(a.crf), "-pix_fmt", "yuv420p", str(job["video"])],
        stdin=subprocess.PIPE)
    moved_truth = np.zeros((frames, 68, 2))
    for k in range(frames):
        turned = (job["avatar_landmarks"](job["style"] @ truth[k]) - pivot) @ turns[k].T + pivot
        displacement = (turned - rest)[:, :2] * [1, -1]  # frontal projection, y down
        moved = crop_points + displacement @ linear.T
        face = cv2.pyrDown(warp.warp(moved))  # pixel q of the half-size face is pixel 2q of the crop
        m = motion[k]
        half = np.c_[2 * m[:, :2], m[:, 2]]
        frame = cv2.warpAffine(face, half, (a.width, a.height), flags=cv2.INTER_LINEAR,
                               borderMode=cv2.BORDER_REPLICATE)
        if a.noise > 0:
            frame = np.clip(frame + rng.normal(0, a.noise, frame.shape), 0, 255).astype(np.uint8)
        moved_truth[k] = moved @ m[:, :2].T + m[:, 2]
        encoder.stdin.write(frame.tobytes())
    encoder.stdin.close()
    if encoder.wait() != 0:
        raise SystemExit(f"bench_animation_photos: ffmpeg failed on {job['video']}")
    return moved_truth


MIRROR = ([16 - i for i in range(17)] + [26 - i for i in range(10)] + [27, 28, 29, 30] + [35, 34, 33, 32, 31]
          + [45, 44, 43, 42, 47, 46, 39, 38, 37, 36, 41, 40] + [54, 53, 52, 51, 50, 49, 48, 59, 58, 57, 56, 55]
          + [64, 63, 62, 61, 60, 67, 66, 65])


def mirror_points(points, width):
    flipped = points.copy()
    flipped[:, 0] = width - 1 - flipped[:, 0]
    return flipped[MIRROR]


# --- tracking and scoring --------------------------------------------------------------------

def track_clip(job, extra):
    a = job["args"]
    command = [a.ft_track, "--video", str(job["video"]), "--avatar", a.avatar, "--csv", str(job["csv"]),
               "--threads", "1"] + (["--model", a.model] if a.model else []) + extra
    done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        raise SystemExit(f"bench_animation_photos: ft-track failed on {job['video']}: {done.stderr.strip()}")


def reuse_clip(job):
    """The moved truth of a clip tracked by an earlier run into the same --work."""
    saved = job["csv"].with_suffix(".truth.npy")
    if not (saved.is_file() and job["csv"].is_file()):
        raise SystemExit(f"bench_animation_photos: {saved}: --retarget-only needs the clips of an earlier run "
                         "with the same --work, --list, --count, --seconds and --mirror")
    return np.load(saved)


def retarget_clip(job, extra):
    a = job["args"]
    command = [a.ft_retarget, "--landmarks", str(job["csv"]), "--avatar", a.avatar, "--csv", str(job["animation"]),
               "--fps", str(FPS)] + extra
    done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        raise SystemExit(f"bench_animation_photos: ft-retarget failed on {job['csv']}: {done.stderr.strip()}")


def read_tracking_csv(path, names):
    """(tracked mask, landmarks frames x 68 x 2, coefficients frames x shapes) of an ft-track CSV."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    tracked = np.array([row["success"] == "1" for row in rows])
    landmarks = np.full((len(rows), 68, 2), np.nan)
    coefficients = np.full((len(rows), len(names)), np.nan)
    for k, row in enumerate(rows):
        if not tracked[k]:
            continue
        landmarks[k, :, 0] = [float(row[f"x_{i}"]) for i in range(68)]
        landmarks[k, :, 1] = [float(row[f"y_{i}"]) for i in range(68)]
        coefficients[k] = [float(row[n]) for n in names]
    return tracked, landmarks, coefficients


def pearson(a, b):
    if np.std(a) < 1e-9 or np.std(b) < 1e-9:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def gain(estimate, truth):
    """The least-squares slope of `estimate` on `truth` (how far the estimate moves per unit of truth)."""
    spread = np.var(truth)
    if spread < 1e-12:
        return float("nan")
    return float(np.mean((truth - truth.mean()) * (estimate - estimate.mean())) / spread)


def score_clip(names, truth, mixed, moved_truth, tracked, landmarks, estimate):
    column = {n: j for j, n in enumerate(names)}
    ok = tracked & ~np.isnan(estimate).any(1)
    t, e = truth[ok], estimate[ok]
    group = lambda x, shapes: x[:, [column[n] for n in shapes]].mean(1)
    scored = [j for j, n in enumerate(names) if not n.startswith(NOT_SCORED)]
    still = [j for j in scored if truth[:, j].max() == 0 and j not in mixed]
    eye = lambda p: np.linalg.norm(p[:, 36] - p[:, 45], axis=1)
    opening = lambda p, pairs: np.mean([np.linalg.norm(p[:, a] - p[:, b], axis=1) for a, b in pairs], 0) / eye(p)
    lids = ((37, 41), (38, 40), (43, 47), (44, 46))
    lips = ((61, 67), (62, 66), (63, 65))
    brow_height = lambda p: np.linalg.norm(p[:, 17:27].mean(1) - p[:, 36:48].mean(1), axis=1) / eye(p)
    nme = np.linalg.norm(landmarks[ok] - moved_truth[ok], axis=2).mean(1) / eye(moved_truth[ok])
    wide = [column["eyeWideLeft"], column["eyeWideRight"]]
    squint = [column["eyeSquintLeft"], column["eyeSquintRight"]]
    brow = [(column["browDownLeft"], column["browDownRight"]), (column["browOuterUpLeft"], column["browOuterUpRight"])]
    return {
        "tracked": ok.mean(),
        "nme": float(np.mean(nme)),
        "r_lids": pearson(opening(landmarks[ok], lids), opening(moved_truth[ok], lids)),
        "r_lips": pearson(opening(landmarks[ok], lips), opening(moved_truth[ok], lips)),
        "gain_lids": gain(opening(landmarks[ok], lids), opening(moved_truth[ok], lids)),
        "gain_lips": gain(opening(landmarks[ok], lips), opening(moved_truth[ok], lips)),
        "r_brow_height": pearson(brow_height(landmarks[ok]), brow_height(moved_truth[ok])),
        "r_jaw": pearson(t[:, column["jawOpen"]], e[:, column["jawOpen"]]),
        "r_smile": pearson(group(t, SMILE), group(e, SMILE)),
        "r_blink": pearson(group(t, BLINK), group(e, BLINK)),
        "r_brows": pearson(group(t, BROWS), group(e, BROWS)),
        "mae": float(np.abs(t[:, scored] - e[:, scored]).mean()),
        "still": float(e[:, still].mean()),
        "rare": float(group(e, RARE).mean()),
        "clash": float(np.minimum(e[:, wide], e[:, squint]).mean()),
        "asym": float(np.mean([np.abs(e[:, l] - e[:, r]).mean() for l, r in brow])),
        "busy": int((e[:, scored].mean(0) > 0.3).sum()),
    }


FIGURES = ("tracked", "nme", "r_lids", "r_lips", "gain_lids", "gain_lips", "r_brow_height", "r_jaw", "r_smile", "r_blink", "r_brows", "mae", "still", "rare", "clash", "asym",
           "busy")


def print_table(names, scores):
    print("clip " + " ".join(f"{f:>8}" for f in FIGURES))
    for name, s in zip(names, scores):
        print(f"{name[:40]:40} " + " ".join(f"{s[f]:8.3f}" for f in FIGURES))
    mean = {f: float(np.nanmean([s[f] for s in scores])) for f in FIGURES}
    print("mean" + " " * 37 + " ".join(f"{mean[f]:8.3f}" for f in FIGURES))
    return mean


# --- the run ---------------------------------------------------------------------------------

def parse_arguments():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default=os.environ.get("FACETRACK_DATA", "../shared"))
    parser.add_argument("--list", default="data/300w-train-dev.txt", help="photo list, relative to --data")
    parser.add_argument("--count", type=int, default=20, help="clips (the first suitable photos of the list)")
    parser.add_argument("--seconds", type=float, default=12.0)
    parser.add_argument("--iod", type=float, default=64.0, help="pixels between the outer eye corners")
    parser.add_argument("--max-yaw", type=float, default=15.0, help="the head turns left and right this far, degrees")
    parser.add_argument("--max-pitch", type=float, default=8.0, help="and up and down this far")
    parser.add_argument("--width", type=int, default=400)
    parser.add_argument("--height", type=int, default=300)
    parser.add_argument("--noise", type=float, default=5.0, help="sensor noise, grey levels (sd)")
    parser.add_argument("--crf", type=int, default=28, help="x264 quality (higher: more compression)")
    parser.add_argument("--style", type=float, default=0.3,
                        help="how far each person's expressions stray from the avatar's (0: not at all)")
    parser.add_argument("--mirror", action="store_true", help="flip the photos left to right")
    parser.add_argument("--talkative", action="store_true",
                        help="a short neutral start, the events nearly back to back, mostly talking")
    parser.add_argument("--model", default="", help="ft-track --model (default: the shipped model)")
    parser.add_argument("--avatar", default="")
    parser.add_argument("--ft-track", default="build/bin/ft-track")
    parser.add_argument("--ft-retarget", default="build/bin/ft-retarget")
    parser.add_argument("--work", default="", help="keep the clips and CSVs here")
    parser.add_argument("--retarget-only", action="store_true",
                        help="animate the landmarks an earlier run tracked into --work again, by ft-retarget with "
                             "the extra options (to try retargeting options without tracking again)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--per-clip", action="store_true", help="a line per clip")
    args, extra = parser.parse_known_args()
    if args.retarget_only and not args.work:
        raise SystemExit("bench_animation_photos: --retarget-only needs the --work of an earlier run")
    if extra and extra[0] == "--":
        extra = extra[1:]
    data = pathlib.Path(args.data)
    args.avatar = args.avatar or str(data / "avatars/ict-face/ict-face.glb")
    tool = ("--ft-retarget", args.ft_retarget) if args.retarget_only else ("--ft-track", args.ft_track)
    for option, path in (("--avatar", args.avatar), tool, ("--list", data / args.list)):
        if not pathlib.Path(path).is_file():
            raise SystemExit(f"bench_animation_photos: {path}: {option}: no such file")
    if shutil.which("ffmpeg") is None:
        raise SystemExit("bench_animation_photos: ffmpeg: not found (it encodes the clips)")
    return args, extra, data


def choose_photos(args, data):
    root = data / "data/300w-train"
    chosen = []
    for name in (data / args.list).read_text().split():
        points = read_pts(root / (name + ".pts"))
        if suitable(points, min_iod=1.2 * args.iod):
            chosen.append((name, photo_path(root, name), points))
        if len(chosen) == args.count:
            break
    return chosen


def main():
    # A figure no clip has (a script without smiles, say) is nan, not a warning.
    warnings.filterwarnings("ignore", "Mean of empty slice")
    args, extra, data = parse_arguments()
    avatar = facetrack.Avatar.load(args.avatar)
    names = avatar.names
    rest = avatar.landmarks({})
    photos = choose_photos(args, data)
    print(f"bench_animation_photos: {len(photos)} clips of {args.seconds:g} s, iod {args.iod:g} px, "
          f"noise {args.noise:g}, crf {args.crf}{', mirrored' if args.mirror else ''}", file=sys.stderr)
    work = pathlib.Path(args.work) if args.work else pathlib.Path(tempfile.mkdtemp(prefix="ft-anim-photos-"))
    work.mkdir(parents=True, exist_ok=True)
    frames = int(args.seconds * FPS)
    jobs = []
    for k, (name, photo, points) in enumerate(photos):
        rng = np.random.default_rng([args.seed, k])
        style, mixed = expression_style(names, args.style, np.random.default_rng([args.seed, k, 2]))
        jobs.append({"style": style, "mixed": mixed, "args": args, "seed": [args.seed, k, 1], "photo": photo, "points": points,
                     "avatar_rest": rest, "avatar_landmarks": avatar.landmarks,
                     "truth": expression_script(names, frames, rng, args.talkative),
                     "video": work / f"{k:03d}-{name}.mp4", "csv": work / f"{k:03d}-{name}.csv",
                     "animation": work / f"{k:03d}-{name}{'.retarget' if args.retarget_only else ''}.csv"})
    try:
        if args.retarget_only:
            moved = [reuse_clip(job) for job in jobs]
            with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
                list(pool.map(lambda job: retarget_clip(job, extra), jobs))
        else:
            moved = [render_clip(job) for job in jobs]
            with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
                list(pool.map(lambda job: track_clip(job, extra), jobs))
        scores = []
        for job, truth_points in zip(jobs, moved):
            np.save(job["csv"].with_suffix(".truth.npy"), truth_points)
            tracked, landmarks, estimate = read_tracking_csv(job["animation"], names)
            scores.append(score_clip(names, job["truth"], job["mixed"], truth_points, tracked, landmarks, estimate))
        if args.per_clip:
            print_table([p[0] for p in photos], scores)
        else:
            mean = {f: float(np.nanmean([s[f] for s in scores])) for f in FIGURES}
            print(" ".join(f"{f} {mean[f]:.3f}" for f in FIGURES))
    finally:
        if not args.work:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
