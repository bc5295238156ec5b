"""The Python API without the shared data: errors raise facetrack.Error with the C++ message, the
options mirror the C++ structs with their validation, images are checked, and a blank image or
frame is a status, not an error."""

import copy
import pathlib
import tempfile
import unittest

import numpy as np

import facetrack


class Errors(unittest.TestCase):
    def test_error_is_a_runtime_error(self):
        self.assertTrue(issubclass(facetrack.Error, RuntimeError))
        self.assertEqual(facetrack.Error.__module__, "facetrack")

    def test_a_missing_model_names_the_file(self):
        with self.assertRaisesRegex(facetrack.Error, "no-such-model.ftm"):
            facetrack.FaceModel.load("no-such-model.ftm")

    def test_a_file_that_is_not_a_model_is_refused_with_the_library_message(self):
        with tempfile.TemporaryDirectory() as tmp:
            bad = pathlib.Path(tmp) / "bad.ftm"
            bad.write_bytes(b"not a model at all")
            with self.assertRaises(facetrack.Error) as raised:
                facetrack.FaceModel.load(bad)
            self.assertIn(str(bad), str(raised.exception))

    def test_a_missing_avatar_names_the_path(self):
        with self.assertRaisesRegex(facetrack.Error, "no-such-avatar.glb"):
            facetrack.Avatar.load("no-such-avatar.glb")

    def test_a_missing_3d_landmark_file_names_it(self):
        with self.assertRaisesRegex(facetrack.Error, "no-such-head.txt"):
            facetrack.HeadPoseEstimator.load_landmarks_3d("no-such-head.txt")


class Options(unittest.TestCase):
    def test_defaults_are_the_cpp_defaults(self):
        fit = facetrack.FitOptions()
        self.assertEqual(fit.windows, [7, 5])
        self.assertEqual(fit.method, facetrack.FitMethod.ClmAam)
        self.assertEqual(fit.texture_weight, 0.4)
        tracker = facetrack.TrackerOptions()
        self.assertEqual(tracker.tracking_fit.windows, [7])
        self.assertEqual(tracker.detection_fit.texture_descent, facetrack.TextureDescent.Auto)
        self.assertEqual(tracker.tracking_fit.texture_descent, facetrack.TextureDescent.ProjectOut)
        self.assertEqual(tracker.min_confidence, 0.01)
        self.assertEqual(tracker.cut_correlation, 0.5)
        self.assertEqual((tracker.own_texture_weight, tracker.own_texture_update), (0.75, 0.1))
        self.assertEqual(facetrack.SequenceRetargetOptions().mode, facetrack.CalibrationMode.Offline)
        retarget = facetrack.RetargetOptions()
        self.assertEqual((retarget.alternations, retarget.joint_iterations), (8, 0))
        calibration = facetrack.NeutralCalibrationOptions()
        self.assertEqual((calibration.rounds, calibration.max_frames), (8, 90))
        self.assertEqual((calibration.fit_alternations, calibration.fit_joint_iterations), (2, 0))
        self.assertEqual(facetrack.NeutralFrameOptions().fitted_candidates, 12)
        self.assertEqual(facetrack.Animator.default_options().mode, facetrack.CalibrationMode.Live)

    def test_keywords_set_fields_and_are_validated(self):
        fit = facetrack.FitOptions(windows=[9, 7], iterations=4, method="clm")
        self.assertEqual((fit.windows, fit.iterations, fit.method), ([9, 7], 4, facetrack.FitMethod.Clm))
        with self.assertRaisesRegex(facetrack.Error, "texture_weight must be in"):
            facetrack.FitOptions(texture_weight=2.0)
        with self.assertRaisesRegex(facetrack.Error, "own_texture_weight must be in"):
            facetrack.TrackerOptions(own_texture_weight=1.5)
        with self.assertRaisesRegex(facetrack.Error, "window sizes must be odd"):
            facetrack.FitOptions(windows=[8])
        with self.assertRaisesRegex(facetrack.Error, "'kde2' is not a response approximation"):
            facetrack.FitOptions(approximation="kde2")
        with self.assertRaisesRegex(TypeError, "has no option 'iteration'.*iterations"):
            facetrack.FitOptions(iteration=3)
        with self.assertRaisesRegex(TypeError, "FitOptions.iterations"):
            facetrack.FitOptions(iterations="three")
        with self.assertRaisesRegex(TypeError, "FitOptions.iterations"):
            facetrack.FitOptions(iterations=True)

    def test_attributes_are_checked_when_used(self):
        options = facetrack.TrackerOptions()
        options.redetect_interval = 0
        with self.assertRaisesRegex(facetrack.Error, "redetect_interval"):
            options.validate()
        model = facetrack.FaceModel.load()
        with self.assertRaisesRegex(facetrack.Error, "redetect_interval"):
            facetrack.Tracker(model, options)
        fit = facetrack.FitOptions()
        fit.iterations = 1000
        with self.assertRaisesRegex(facetrack.Error, "at most 100 iterations"):
            facetrack.ImageAligner(model, fit_options=fit)
        step = facetrack.FineTextureStepOptions()
        step.window = 4
        with self.assertRaisesRegex(facetrack.Error, "window must be odd"):
            step.validate()
        with self.assertRaisesRegex(facetrack.Error, "window must be odd"):
            facetrack.ImageAligner(model, fine_texture_step=step)
        options = facetrack.TrackerOptions()
        options.detection_fine_texture_step.texture_weight = 2.0
        with self.assertRaisesRegex(facetrack.Error, "texture weight"):
            facetrack.Tracker(model, options)

    def test_nested_options_are_changed_in_place_and_copies_are_values(self):
        options = facetrack.TrackerOptions()
        options.detection_fit.iterations = 5
        self.assertEqual(options.detection_fit.iterations, 5)
        twin = copy.deepcopy(options)
        self.assertEqual(twin, options)
        twin.tracking_fit.prior_weight = 3.0
        self.assertNotEqual(twin, options)
        self.assertIn("min_confidence=0.015", repr(options))

    def test_enum_words(self):
        self.assertEqual(facetrack.FitMethod("clm+aam"), facetrack.FitMethod.ClmAam)
        self.assertEqual(facetrack.TextureDescent.ProjectOut.word, "project-out")


class Images(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.model = facetrack.FaceModel.load()

    def test_the_shipped_model(self):
        self.assertEqual(self.model.num_landmarks, 68)
        self.assertTrue(self.model.has_profile_views)
        self.assertTrue(self.model.has_still_image_patches)
        self.assertTrue(self.model.has_fine_texture_regressor)
        self.assertFalse(self.model.head_pose.empty)
        self.assertTrue(pathlib.Path(facetrack.FaceModel.default_path()).is_file())

    def test_no_face_is_a_status(self):
        aligner = facetrack.ImageAligner(self.model)
        r = aligner.align(np.full((240, 320), 128, np.uint8))
        self.assertFalse(r.found)
        self.assertEqual(r.confidence, 0.0)
        self.assertIsNone(r.landmarks)
        tracker = facetrack.Tracker(self.model)
        t = tracker.track(np.full((240, 320, 3), 128, np.uint8))
        self.assertFalse(t.success)
        self.assertEqual(t.status, facetrack.TrackStatus.Lost)
        self.assertIsNone(t.landmarks)
        self.assertIsNone(t.pose)
        self.assertTrue(t.reason)
        self.assertEqual(tracker.statistics.frames, 1)

    def test_bad_images_raise(self):
        aligner = facetrack.ImageAligner(self.model)
        for image, message in [
            ([[0, 1], [2, 3]], "expected a numpy array"),
            (np.zeros((10, 10), np.int32), "unsupported dtype int32"),
            (np.zeros((0, 10), np.uint8), "empty image"),
            (np.zeros((10, 10, 2), np.uint8), "2 channels"),
            (np.zeros((10,), np.uint8), "1 dimensions"),
        ]:
            with self.subTest(message=message):
                with self.assertRaisesRegex(facetrack.Error, message):
                    aligner.align(image)

    def test_read_only_and_bgra_arrays_are_taken(self):
        aligner = facetrack.ImageAligner(self.model)
        grey = np.full((120, 160), 128, np.uint8)
        grey.setflags(write=False)  # e.g. np.frombuffer over bytes: read in place, never written
        self.assertFalse(aligner.align(grey).found)
        self.assertFalse(aligner.align(np.full((120, 160, 4), 128, np.uint8)).found)
        np.testing.assert_array_equal(grey, 128)

    def test_to_gray_is_the_library_conversion(self):
        bgr = np.zeros((2, 2, 3), np.uint8)
        bgr[0, 0] = (255, 0, 0)  # blue
        bgr[0, 1] = (0, 0, 255)  # red
        grey = facetrack.to_gray(bgr)
        self.assertEqual(grey.dtype, np.uint8)
        self.assertEqual(grey.shape, (2, 2))
        self.assertEqual((grey[0, 0], grey[0, 1], grey[1, 0]), (29, 76, 0))  # 0.114 B, 0.299 R
        np.testing.assert_array_equal(facetrack.to_gray(np.full((2, 2), 0.5, np.float32)), np.full((2, 2), 128))


class Documentation(unittest.TestCase):
    def test_every_class_and_method_has_a_docstring(self):
        for name in facetrack.__all__:
            obj = getattr(facetrack, name)
            if name.startswith("__"):
                continue
            with self.subTest(name=name):
                self.assertTrue((obj.__doc__ or "").strip(), name)
            if not isinstance(obj, type):
                continue
            for member, value in vars(obj).items():
                if member.startswith("_") or not callable(value) and not isinstance(value, property):
                    continue
                if isinstance(value, (int, float)) or type(value) is obj:  # enum values
                    continue
                if hasattr(obj, "__members__") and member == "value":  # pybind11's own, as enum.Enum's
                    continue
                with self.subTest(member=f"{name}.{member}"):
                    self.assertTrue((getattr(value, "__doc__", None) or "").strip(), f"{name}.{member}")


if __name__ == "__main__":
    unittest.main()
