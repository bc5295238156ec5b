"""The Python benchmarks measure as ft-eval does. bench_moving_photos.py (and the benchmarks that
read photos through it) compares the tracker's landmarks, 0-based pixel centres, with the .pts
truth: the truth must be read in the same convention (the files are 1-based), or every figure
carries a pixel of error that is not the tracker's. bench_animation_photos.py warps photos onto
landmarks it moved: the texture must go where the truth says it went."""

import csv
import pathlib
import sys
import tempfile
import unittest

import cv2
import numpy as np

import support

sys.path.insert(0, str(support.SOURCE_DIR / "benchmarks" / "python"))
import bench_animation_photos  # noqa: E402
import bench_moving_photos  # noqa: E402
import error_anatomy  # noqa: E402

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


def textured_crop(size=240, seed=3):
    """A smooth random texture (so that bilinear sampling is nearly exact) and a face's 68 points
    on it: a dev photo's, scaled into the crop."""
    rng = np.random.default_rng(seed)
    noise = rng.uniform(0, 255, (size // 8, size // 8, 3)).astype(np.float32)
    crop = cv2.resize(noise, (size, size), interpolation=cv2.INTER_CUBIC)
    crop = cv2.GaussianBlur(crop, (0, 0), 4).clip(0, 255).astype(np.uint8)
    name = support.shared("data/300w-train-dev.txt").read_text().split()[0]
    points = bench_animation_photos.read_pts(support.shared("data/300w-train") / (name + ".pts"))
    lo, hi = points.min(0), points.max(0)
    points = (points - 0.5 * (lo + hi)) * (0.45 * size / (hi - lo).max()) + 0.5 * size
    return crop, points


class ExpressionClipTruth(unittest.TestCase):
    def test_unmoved_landmarks_leave_the_photo_as_it_is(self):
        crop, points = textured_crop()
        warp = bench_animation_photos.ExpressionWarp(crop, points)
        np.testing.assert_array_equal(warp.warp(points), crop)

    def test_the_texture_under_each_landmark_moves_with_it(self):
        crop, points = textured_crop()
        warp = bench_animation_photos.ExpressionWarp(crop, points)
        moved = points.copy()
        moved[48:68] += [0.0, 3.0]  # the mouth moves down 3 px, the rest stays
        moved[36:48] += [2.0, -1.0]  # the eyes move right and up
        image = warp.warp(moved).astype(np.float32)
        original = crop.astype(np.float32)
        for k in list(range(36, 48)) + [48, 54]:  # not the inner lips: an opening mouth is filled dark
            x, y = moved[k]
            at_moved = cv2.getRectSubPix(image, (1, 1), (float(x), float(y)))[0, 0]
            at_rest = cv2.getRectSubPix(original, (1, 1), (float(points[k, 0]), float(points[k, 1])))[0, 0]
            np.testing.assert_allclose(at_moved, at_rest, atol=3.0, err_msg=f"landmark {k}")

    def test_an_opened_mouth_is_dark_inside(self):
        crop, points = textured_crop()
        points[[61, 62, 63]] = points[[67, 66, 65]]  # a closed mouth
        warp = bench_animation_photos.ExpressionWarp(crop, points)
        moved = points.copy()
        moved[[65, 66, 67]] += [0.0, 8.0]
        moved[55:60] += [0.0, 8.0]
        inside = 0.5 * (moved[62] + moved[66])
        pixel = warp.warp(moved)[int(round(inside[1])), int(round(inside[0]))]
        self.assertLess(int(pixel.max()), 70)

    def test_the_similarity_onto_a_face_is_recovered(self):
        rng = np.random.default_rng(5)
        source = rng.normal(size=(68, 2))
        angle, scale, shift = 0.3, 7.5, np.array([120.0, -40.0])
        linear = scale * np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        fitted, translation = bench_animation_photos.umeyama_2d(source, source @ linear.T + shift)
        np.testing.assert_allclose(fitted, linear, atol=1e-9)
        np.testing.assert_allclose(translation, shift, atol=1e-9)

    def test_mirrored_points_swap_sides(self):
        points = bench_animation_photos.read_pts(
            support.shared("data/300w-train") / (support.shared("data/300w-train-dev.txt").read_text().split()[0] + ".pts"))
        flipped = bench_animation_photos.mirror_points(points, 500)
        np.testing.assert_allclose(bench_animation_photos.mirror_points(flipped, 500), points)
        self.assertAlmostEqual(flipped[36, 0], 499 - points[45, 0])  # the right eye's outer corner
        self.assertAlmostEqual(flipped[8, 0], 499 - points[8, 0])  # the chin stays the chin

    def test_the_gain_is_how_far_the_estimate_follows_the_truth(self):
        truth = np.random.default_rng(2).uniform(0.0, 0.2, 300)
        noise = np.random.default_rng(3).normal(0.0, 0.002, 300)
        self.assertAlmostEqual(bench_animation_photos.gain(0.7 * truth + 0.01 + noise, truth), 0.7, delta=0.02)
        self.assertAlmostEqual(bench_animation_photos.gain(truth, truth), 1.0)
        self.assertTrue(np.isnan(bench_animation_photos.gain(truth, np.full(300, 0.1))))

    def test_the_script_has_neutral_stretches_and_every_event(self):
        names = ["browInnerUp", "browOuterUpLeft", "browOuterUpRight", "eyeBlinkLeft", "eyeBlinkRight", "jawOpen",
                 "mouthSmileLeft", "mouthSmileRight", "cheekPuff"]
        truth = bench_animation_photos.expression_script(names, 3600, np.random.default_rng(1))
        self.assertTrue(np.all(truth[:45] == 0))  # the neutral start
        self.assertGreater(np.mean(truth.max(1) == 0), 0.25)
        for j, name in enumerate(names[:-1]):
            self.assertGreater(truth[:, j].max(), 0.3, name)
        self.assertEqual(truth[:, -1].max(), 0.0)
        self.assertTrue(np.all((truth >= 0) & (truth <= 1)))

    def test_a_talkative_script_leaves_the_face_less_neutral(self):
        names = ["browInnerUp", "browOuterUpLeft", "browOuterUpRight", "eyeBlinkLeft", "eyeBlinkRight", "jawOpen",
                 "mouthSmileLeft", "mouthSmileRight"]
        calm = bench_animation_photos.expression_script(names, 3600, np.random.default_rng(1))
        talkative = bench_animation_photos.expression_script(names, 3600, np.random.default_rng(1), talkative=True)
        neutral = lambda truth: np.mean(truth.max(1) < 0.02)
        self.assertLess(neutral(talkative), 0.75 * neutral(calm))
        self.assertGreater(talkative[9:45].max(), 0.0)  # expressive before the calm script's neutral start ends
        self.assertTrue(np.all((talkative >= 0) & (talkative <= 1)))


class ErrorAnatomy(unittest.TestCase):
    """error_anatomy.py splits the jaw's error along and across its contour, and the mouths into open
    and closed: known moves of the truth must come out as what they are."""

    def truth(self, k=0):
        name = support.shared("data/300w-train-dev.txt").read_text().split()[k]
        return name, bench_moving_photos.read_pts(support.shared("data/300w-train") / (name + ".pts"))

    def test_a_slide_along_the_jaw_is_along_it_and_nothing_is_left_without_it(self):
        name, truth = self.truth()
        before = truth[np.maximum(error_anatomy.JAW - 1, 0)]
        after = truth[np.minimum(error_anatomy.JAW + 1, 16)]
        tangent = (after - before) / np.linalg.norm(after - before, axis=1, keepdims=True)
        moved = truth.copy()
        moved[:17] += 0.02 * error_anatomy.inter_ocular(truth) * tangent
        a = error_anatomy.anatomy({name: moved}, {name: truth}, 0.1)
        self.assertAlmostEqual(a["jaw_along"], 0.02, places=9)
        self.assertAlmostEqual(a["jaw_across"], 0.0, places=9)
        self.assertAlmostEqual(a["jaw_along_left"], 0.0, places=9)

    def test_a_mouth_opened_in_the_truth_is_counted_open_with_its_opening(self):
        truths, estimates = {}, {}
        for k in range(40):  # six dev photos with closed mouths
            name, truth = self.truth(k)
            if error_anatomy.inner_lip_gap(truth) < 0.05 * error_anatomy.inter_ocular(truth):
                truths[name], estimates[name] = truth, truth.copy()
            if len(truths) == 6:
                break
        self.assertEqual(len(truths), 6)
        first = next(iter(truths))
        opened = truths[first].copy()
        opened[[65, 66, 67]] += [0.0, 0.3 * error_anatomy.inter_ocular(opened)]  # the lower inner lip down
        truths[first] = opened
        a = error_anatomy.anatomy(estimates, truths, 0.1)
        self.assertEqual((a["faces"], a["open_faces"]), (6, 1))
        # The estimate kept the closed mouth: its opening falls short of the truth's by what the
        # truth moved, and only the open mouth carries an error.
        self.assertAlmostEqual(a["open_true_gap"] - a["open_gap"], 0.3, delta=0.05)
        self.assertGreater(a["open_inner_lips"], 0.0)
        self.assertEqual(a["closed_nme"], 0.0)


if __name__ == "__main__":
    unittest.main()
