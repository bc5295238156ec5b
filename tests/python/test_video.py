"""Tracker and Animator against ft-track --video on the same clip (the first 100 frames of the demo
video, read with cv2): the landmarks within 0.01 px and the head pose as the CSV writes them; the
animator's coefficients equal to ft-track --avatar's."""

import math
import pathlib
import sys
import tempfile
import threading
import unittest

import cv2
import numpy as np

import facetrack
import support


def read_clip(path, frames):
    capture = cv2.VideoCapture(str(path))
    fps = capture.get(cv2.CAP_PROP_FPS) or 25.0
    clip = []
    while len(clip) < frames:
        ok, frame = capture.read()
        if not ok:
            break
        clip.append(frame)
    return clip, fps


class VideoMatchesFtTrack(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        video = support.shared("video/talking-face.mp4")
        cls.avatar_path = support.shared("avatars/ict-face/ict-face.glb")
        cls.clip, cls.fps = read_clip(video, support.CLIP_FRAMES)
        cls.model = facetrack.FaceModel.load()
        tracker = facetrack.Tracker(cls.model)
        cls.tracked = [tracker.track(frame) for frame in cls.clip]
        cls.tmp = tempfile.TemporaryDirectory()
        out = pathlib.Path(cls.tmp.name)
        clip_args = ["--video", video, "--max-frames", len(cls.clip)]
        support.run_ft_track(*clip_args, "--csv", out / "track.csv")
        cls.expected = support.read_tracking_csv(out / "track.csv")
        support.run_ft_track(*clip_args, "--avatar", cls.avatar_path, "--neutral-frame", 0, "--smoothing-radius", 0,
                             "--csv", out / "first.csv")
        cls.expected_first_neutral = support.read_tracking_csv(out / "first.csv")
        support.run_ft_track(*clip_args, "--avatar", cls.avatar_path, "--live-calibration", "--csv", out / "live.csv")
        cls.expected_live = support.read_tracking_csv(out / "live.csv")
        cls.avatar = facetrack.Avatar.load(cls.avatar_path)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def animate(self, options):
        animator = facetrack.Animator(self.avatar, options)
        coefficients, poses = [], []
        for i, t in enumerate(self.tracked):
            coefficients.append(animator.push(t, i / self.fps))
            poses.append(animator.pose)
        return animator, coefficients, poses

    def assert_coefficients_equal(self, got, expected, frames):
        for i in frames:
            with self.subTest(frame=i):
                self.assertEqual(set(got[i]), set(expected[i]["coefficients"]) if expected[i]["success"] else set())
                for name, value in expected[i]["coefficients"].items():
                    self.assertAlmostEqual(got[i][name], value, delta=2e-6, msg=name)  # the CSV's 6 decimals

    def test_the_clip_is_the_one_ft_track_read(self):
        self.assertEqual(len(self.clip), support.CLIP_FRAMES)
        self.assertEqual(len(self.expected), len(self.clip))

    def test_landmarks_and_confidence_equal_ft_track(self):
        tracked, largest = 0, 0.0
        for i, (t, row) in enumerate(zip(self.tracked, self.expected)):
            with self.subTest(frame=i):
                self.assertEqual(t.success, row["success"])
                self.assertAlmostEqual(t.confidence, row["confidence"], delta=1e-5 * max(1.0, row["confidence"]))
                if not row["success"]:
                    self.assertIsNone(t.landmarks)
                    continue
                tracked += 1
                self.assertEqual(t.landmarks.shape, (68, 2))
                difference = np.abs(t.landmarks - np.array(row["landmarks"])).max()
                largest = max(largest, difference)
                self.assertLess(difference, 0.01)
        self.assertGreaterEqual(tracked, 0.95 * len(self.clip))
        # The figure of docs/results.md (ctest -R python_test_video -V).
        print(f"\nTracker vs ft-track --video: {tracked} of {len(self.clip)} frames tracked, "
              f"largest landmark difference {largest:.2g} px (the CSV's 3 decimals)", file=sys.stderr)

    def test_pose_is_the_csv_pose(self):
        for i, (t, row) in enumerate(zip(self.tracked, self.expected)):
            if not row["success"]:
                continue
            with self.subTest(frame=i):
                got, want = t.pose, row["pose"]
                self.assertEqual(got.shape, (6,))
                np.testing.assert_allclose(got[:3], want[:3], atol=1e-6)  # radians, 6 decimals
                self.assertAlmostEqual(got[3], want[3], delta=1e-6 * want[3])  # 8 significant digits
                np.testing.assert_allclose(got[4:], want[4:], atol=1e-3)  # pixels, 3 decimals
                np.testing.assert_array_equal(t.head_pose.row, got)

    def test_animator_from_the_first_frame_equals_ft_track_avatar_neutral_frame_0(self):
        options = facetrack.Animator.default_options()
        options.neutral_frame = 0
        animator, coefficients, poses = self.animate(options)
        self.assert_coefficients_equal(coefficients, self.expected_first_neutral, range(len(self.clip)))
        for i, row in enumerate(self.expected_first_neutral):
            if row["success"]:
                np.testing.assert_allclose(poses[i][:3], row["pose"][:3], atol=1e-6)
        self.assertEqual(animator.statistics.retargeted, sum(t.success for t in self.tracked))

    def test_live_animator_has_jaw_open_on_every_tracked_frame_and_equals_ft_track_before_the_refinement(self):
        options = facetrack.Animator.default_options()
        options.refine_in_background = False  # reproducible: the refinement at the frame that triggers it
        animator, coefficients, _ = self.animate(options)
        for i, (t, c) in enumerate(zip(self.tracked, coefficients)):
            with self.subTest(frame=i):
                if not t.success:
                    self.assertEqual(c, {})
                    continue
                self.assertEqual(list(c), animator.blendshape_names)
                self.assertTrue(0.0 <= c["jawOpen"] <= 1.0)
        # Until the first refinement (refine_seconds into the window) the key shapes are the first
        # frame's, whether the refinement then runs in the background (ft-track) or not.
        first_frames = [i for i in range(len(self.clip)) if i / self.fps <= options.refine_seconds]
        self.assertGreater(len(first_frames), 5)
        self.assert_coefficients_equal(coefficients, self.expected_live, first_frames)
        self.assertGreater(animator.statistics.calibrations, 1, "the neutral face was refined")
        self.assertIn("still calibrating", animator.calibration_report)

    def test_reset_starts_the_video_again(self):
        tracker = facetrack.Tracker(self.model)
        first = [tracker.track(frame).landmarks for frame in self.clip[:5]]
        tracker.reset()
        again = [tracker.track(frame).landmarks for frame in self.clip[:5]]
        for a, b in zip(first, again):
            np.testing.assert_array_equal(a, b)
        self.assertEqual(tracker.statistics.frames, 10)

    def test_trackers_in_threads_give_the_sequential_results(self):
        frames = self.clip[:15]
        results = [None, None]

        def run(k):
            tracker = facetrack.Tracker(self.model)
            results[k] = [tracker.track(frame).landmarks for frame in frames]

        threads = [threading.Thread(target=run, args=(k,)) for k in range(2)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        for k in range(2):
            for got, t in zip(results[k], self.tracked):
                np.testing.assert_array_equal(got, t.landmarks)

    def test_animator_refuses_what_push_cannot_do(self):
        offline = facetrack.SequenceRetargetOptions()  # the C++ default: Offline holds frames back
        with self.assertRaisesRegex(facetrack.Error, "CalibrationMode.Live"):
            facetrack.Animator(self.avatar, offline)
        later = facetrack.Animator.default_options()
        later.neutral_frame = 3
        with self.assertRaisesRegex(facetrack.Error, "neutral_frame"):
            facetrack.Animator(self.avatar, later)
        with self.assertRaisesRegex(facetrack.Error, "no-such-mean.txt"):
            facetrack.Animator(self.avatar, landmark_mean="no-such-mean.txt")
        animator = facetrack.Animator(self.avatar)
        animator.push(self.tracked[0], 1.0)
        with self.assertRaisesRegex(facetrack.Error, "before the previous frame"):
            animator.push(self.tracked[1], 0.5)
        with self.assertRaisesRegex(facetrack.Error, "finite"):
            animator.push(self.tracked[1], math.nan)

    def test_avatar_evaluates_push_coefficients(self):
        animator = facetrack.Animator(self.avatar)
        coefficients = animator.push(self.tracked[0], 0.0)
        mesh = self.avatar.evaluate(coefficients)
        self.assertEqual(mesh.shape, (self.avatar.num_vertices, 3))
        np.testing.assert_array_equal(self.avatar.evaluate({}), self.avatar.neutral)
        with self.assertRaisesRegex(facetrack.Error, "no blendshape named smile"):
            self.avatar.evaluate({"smile": 1.0})


if __name__ == "__main__":
    unittest.main()
