"""The Python benchmarks measure as ft-eval does. bench_moving_photos.py (and the benchmarks that
read photos through it) compares the tracker's landmarks, 0-based pixel centres, with the .pts
truth: the truth must be read in the same convention (the files are 1-based), or every figure
carries a pixel of error that is not the tracker's."""

import csv
import pathlib
import sys
import tempfile
import unittest

import numpy as np

import support

sys.path.insert(0, str(support.SOURCE_DIR / "benchmarks" / "python"))
import bench_moving_photos  # noqa: E402

PHOTOS = 5


class MovingPhotoTruth(unittest.TestCase):
    def test_a_pts_file_is_read_as_zero_based_pixel_centres(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = pathlib.Path(tmp) / "face.pts"
            points = "".join(f"{1 + k} {1 + 2 * k}\n" for k in range(68))
            path.write_text("version: 1\nn_points: 68\n{\n" + points + "}\n")
            truth = bench_moving_photos.read_pts(path)
        self.assertEqual(truth.shape, (68, 2))
        np.testing.assert_array_equal(truth[0], [0.0, 0.0])
        np.testing.assert_array_equal(truth[67], [67.0, 134.0])

    def test_its_error_on_photos_is_ft_eval_s(self):
        root = support.shared("data/300w-train")
        names = support.shared("data/300w-train-dev.txt").read_text().split()[:PHOTOS]
        with tempfile.TemporaryDirectory() as tmp:
            listing = pathlib.Path(tmp) / "photos.txt"
            listing.write_text("".join(f"{bench_moving_photos.photo_path(root, name)}\n" for name in names))
            results = pathlib.Path(tmp) / "photos.csv"
            support.run_ft_track("--images", listing, "--csv", results)
            per_image = pathlib.Path(tmp) / "per-image.csv"
            support.run_tool("ft-eval", "--truth", root, "--csv", results, "--per-image", per_image)
            with open(per_image, newline="") as f:
                expected = {pathlib.Path(row["file"]).stem: float(row["nme"]) for row in csv.DictReader(f)
                            if row["found"] == "1"}
            fits = support.read_image_csv(results)
        self.assertGreaterEqual(len(expected), PHOTOS - 1)
        for file, (success, _, landmarks) in fits.items():
            name = pathlib.Path(file).stem
            if not success:
                continue
            truth = bench_moving_photos.read_pts(root / (name + ".pts"))
            measured = bench_moving_photos.nme(np.array(landmarks), truth)
            # ft-eval prints 6 significant digits.
            self.assertAlmostEqual(measured, expected[name], delta=1e-5, msg=name)


if __name__ == "__main__":
    unittest.main()
