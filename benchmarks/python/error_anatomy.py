#!/usr/bin/env python3
"""Where the landmark error of still-image fits lies, beyond ft-eval's regions.

ft-eval gives the mean error per region; this splits two of them further, on the photos that
every CSV given found (`ft-track --images` CSVs, or any peer's in the same layout, e.g.
`peer_dlib --csv`), against the labelled truth:

- the jaw (points 0-16): each point's error across the contour (along the normal of the truth's
  contour at that point, through its neighbours) and along it (the tangent), in % of the
  inter-ocular distance (outer eye corners). Along the contour, each face's error is also fitted
  by a slide (every point moved the same way along it) and a stretch (linear in the point's
  place, the two sides moved apart or together), and the mean left after both is printed: what
  is left is the points' own error, the rest is where the contour's ends and middle lie;
- the mouth: the photos whose mouth is open in the truth (inner lips 62 and 66 more than
  --open-gap inter-ocular distances apart) against the others: the mean NME, the outer and inner
  lips' NME, the estimated inner-lip opening against the truth's, and the chin's vertical error.

    PYTHONPATH=build/python python3 benchmarks/python/error_anatomy.py --csv ours.csv [dlib.csv ...] \\
        [--data ../shared] [--images data/300w-train] [--open-gap 0.1]

docs/results.md ("Where the error is left") has its figures for the fit-split model and dlib.
"""

import argparse
import csv
import os
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bench_moving_photos import read_pts  # noqa: E402

JAW = np.arange(17)
OUTER_LIPS = np.arange(48, 60)
INNER_LIPS = np.arange(60, 68)


def read_fits(path):
    """{photo stem: 68 x 2 landmarks} of the found faces of an ft-track --images CSV."""
    fits = {}
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = {"file", "success", "x_67", "y_67"} - set(reader.fieldnames or [])
        if missing:
            raise ValueError("no column " + ", ".join(sorted(missing)))
        for row in reader:
            if row["success"] != "1":
                continue
            points = np.array([[float(row[f"x_{i}"]), float(row[f"y_{i}"])] for i in range(68)])
            fits[pathlib.Path(row["file"]).stem] = points
    return fits


def inter_ocular(truth):
    return np.linalg.norm(truth[36] - truth[45])


def jaw_components(estimate, truth):
    """The jaw points' errors along the truth contour's tangent and normal (two 17-vectors, in
    inter-ocular distances; the tangent points from point 0 towards point 16)."""
    error = (estimate[JAW] - truth[JAW]) / inter_ocular(truth)
    before = truth[np.maximum(JAW - 1, 0)]
    after = truth[np.minimum(JAW + 1, 16)]
    tangent = after - before
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    return np.sum(error * tangent, axis=1), np.sum(error * normal, axis=1)


def without_slide_and_stretch(along):
    """Each row (a face's 17 errors along the contour) less its least-squares slide and stretch."""
    basis = np.stack([np.ones(17), np.linspace(-1.0, 1.0, 17)], axis=1)
    coefficients, *_ = np.linalg.lstsq(basis, along.T, rcond=None)
    return along - (basis @ coefficients).T


def inner_lip_gap(points):
    return np.linalg.norm(points[66] - points[62])


def anatomy(estimates, truths, open_gap):
    """The figures of one estimate over the photos (dicts by stem, same keys): a dict of numbers."""
    names = sorted(truths)
    along, across, nme, outer, inner, gap, true_gap, chin, is_open = [], [], [], [], [], [], [], [], []
    for name in names:
        estimate, truth = estimates[name], truths[name]
        iod = inter_ocular(truth)
        t, n = jaw_components(estimate, truth)
        along.append(t)
        across.append(n)
        point_error = np.linalg.norm(estimate - truth, axis=1) / iod
        nme.append(point_error.mean())
        outer.append(point_error[OUTER_LIPS].mean())
        inner.append(point_error[INNER_LIPS].mean())
        gap.append(inner_lip_gap(estimate) / iod)
        true_gap.append(inner_lip_gap(truth) / iod)
        chin.append((estimate[8, 1] - truth[8, 1]) / iod)
        is_open.append(true_gap[-1] > open_gap)
    along, across = np.array(along), np.array(across)
    is_open = np.array(is_open, dtype=bool)
    nme, outer, inner = np.array(nme), np.array(outer), np.array(inner)
    gap, true_gap, chin = np.array(gap), np.array(true_gap), np.array(chin)

    def mean(values, which):
        return float(values[which].mean()) if which.any() else float("nan")

    out = {
        "faces": len(names),
        "jaw_across": float(np.abs(across).mean()),
        "jaw_along": float(np.abs(along).mean()),
        "jaw_along_left": float(np.abs(without_slide_and_stretch(along)).mean()),
        "open_faces": int(is_open.sum()),
    }
    for label, which in (("open", is_open), ("closed", ~is_open)):
        out[f"{label}_nme"] = mean(nme, which)
        out[f"{label}_outer_lips"] = mean(outer, which)
        out[f"{label}_inner_lips"] = mean(inner, which)
        out[f"{label}_gap"] = mean(gap, which)
        out[f"{label}_true_gap"] = mean(true_gap, which)
        out[f"{label}_chin_dy"] = mean(chin, which)
    return out


def print_anatomy(label, a):
    pct = lambda v: f"{100 * v:.2f}"  # noqa: E731
    print(f"{label}: {a['faces']} photos")
    print(f"  jaw, % IOD: across the contour {pct(a['jaw_across'])}, along it {pct(a['jaw_along'])} "
          f"({pct(a['jaw_along_left'])} without each face's slide and stretch)")
    for kind in ("open", "closed"):
        count = a["open_faces"] if kind == "open" else a["faces"] - a["open_faces"]
        print(f"  {kind} mouths ({count}): NME {pct(a[f'{kind}_nme'])}, outer lips {pct(a[f'{kind}_outer_lips'])}, "
              f"inner lips {pct(a[f'{kind}_inner_lips'])}; inner-lip opening {a[f'{kind}_gap']:.3f} IOD "
              f"(truth {a[f'{kind}_true_gap']:.3f}), the chin's height error {100 * a[f'{kind}_chin_dy']:+.2f} "
              "(+: below the truth)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--csv", nargs="+", required=True, help="ft-track --images CSVs (or a peer's)")
    parser.add_argument("--data", default=os.environ.get("FACETRACK_DATA", "../shared"), help="the shared data root")
    parser.add_argument("--images", default="data/300w-train", help="the .pts files' folder, relative to --data")
    parser.add_argument("--open-gap", type=float, default=0.1,
                        help="a mouth is open when its inner lips are this many IODs apart in the truth")
    args = parser.parse_args()
    fits = {}
    for path in args.csv:
        if not pathlib.Path(path).is_file():
            raise SystemExit(f"error_anatomy: {path}: no such file")
        try:
            fits[path] = read_fits(path)
        except (KeyError, ValueError) as e:
            raise SystemExit(f"error_anatomy: {path}: not an ft-track --images CSV ({e})")
    common = set.intersection(*(set(f) for f in fits.values()))
    if not common:
        raise SystemExit("error_anatomy: no photo is found in every CSV")
    root = pathlib.Path(args.data) / args.images
    truths = {}
    for name in common:
        pts = root / (name + ".pts")
        if not pts.is_file():
            raise SystemExit(f"error_anatomy: {pts}: no truth for a photo of the CSVs")
        truths[name] = read_pts(pts)
    for path, estimates in fits.items():
        print_anatomy(path, anatomy({k: estimates[k] for k in common}, truths, args.open_gap))


if __name__ == "__main__":
    main()
