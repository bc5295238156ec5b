"""ImageAligner against ft-track --images on the same photos: the photos of the 300-W dev split
read with cv2 give ft-track's landmarks within 0.01 px, with the same found/not-found and
confidence."""

import pathlib
import sys
import tempfile
import unittest

import cv2
import numpy as np

import facetrack
import support

PHOTOS = 20


def dev_photos():
    root = support.shared("data/300w-train")
    names = support.shared("data/300w-train-dev.txt").read_text().split()[:PHOTOS]
    photos = []
    for name in names:
        found = [p for p in (root / (name + ext) for ext in (".jpg", ".png")) if p.exists()]
        if not found:
            raise AssertionError(f"{name}: no image in {root}")
        photos.append(found[0])
    return photos


class ImageAlignerMatchesFtTrack(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.photos = dev_photos()
        cls.tmp = tempfile.TemporaryDirectory()
        listing = pathlib.Path(cls.tmp.name) / "photos.txt"
        listing.write_text("".join(f"{p}\n" for p in cls.photos))
        csv_path = pathlib.Path(cls.tmp.name) / "photos.csv"
        support.run_ft_track("--images", listing, "--csv", csv_path)
        cls.expected = support.read_image_csv(csv_path)
        cls.model = facetrack.FaceModel.load()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_landmarks_equal_ft_track_within_a_hundredth_of_a_pixel(self):
        aligner = facetrack.ImageAligner(self.model)
        found, largest = 0, 0.0
        for photo in self.photos:
            success, confidence, landmarks = self.expected[str(photo)]
            r = aligner.align(cv2.imread(str(photo)))  # BGR, as cv2 reads it
            with self.subTest(photo=photo.name):
                self.assertEqual(r.found, success)
                if not success:
                    self.assertIsNone(r.landmarks)
                    continue
                found += 1
                self.assertEqual(r.landmarks.shape, (68, 2))
                self.assertEqual(r.landmarks.dtype, np.float64)
                difference = np.abs(r.landmarks - np.array(landmarks)).max()
                largest = max(largest, difference)
                self.assertLess(difference, 0.01)
                self.assertAlmostEqual(r.confidence, confidence, delta=1e-5)
        self.assertGreaterEqual(found, PHOTOS - 1, "ft-track finds nearly every dev face")
        # The figure of docs/results.md (ctest -R python_test_images -V).
        print(f"\nImageAligner vs ft-track --images: {found} of {len(self.photos)} photos with a face, "
              f"largest landmark difference {largest:.2g} px (the CSV's 3 decimals)", file=sys.stderr)

    def test_grey_and_bgr_give_the_same_landmarks(self):
        aligner = facetrack.ImageAligner(self.model)
        bgr = cv2.imread(str(self.photos[0]))
        grey = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
        np.testing.assert_array_equal(facetrack.to_gray(bgr), grey)
        np.testing.assert_array_equal(aligner.align(bgr).landmarks, aligner.align(grey).landmarks)

    def test_a_crop_is_read_in_place_and_a_strided_view_is_copied_with_the_same_result(self):
        aligner = facetrack.ImageAligner(self.model)
        bgr = cv2.imread(str(self.photos[0]))
        padded = np.zeros((bgr.shape[0] + 20, bgr.shape[1] + 30, 3), np.uint8)
        padded[10:-10, 15:-15] = bgr
        crop = padded[10:-10, 15:-15]  # rows strided: read in place
        self.assertFalse(crop.flags.c_contiguous)
        planar = np.ascontiguousarray(bgr.transpose(2, 0, 1)).transpose(1, 2, 0)  # pixels not contiguous: copied
        expected = aligner.align(bgr).landmarks
        np.testing.assert_array_equal(aligner.align(crop).landmarks, expected)
        np.testing.assert_array_equal(aligner.align(planar).landmarks, expected)


if __name__ == "__main__":
    unittest.main()
