"""The examples under examples/python run: the video plot (drawn with cv2, as without matplotlib)
and the live loop reading a file as its camera."""

import pathlib
import subprocess
import sys
import tempfile
import unittest

import cv2

import support

EXAMPLES = support.SOURCE_DIR / "examples" / "python"


def run_example(script, *args):
    result = subprocess.run([sys.executable, str(EXAMPLES / script), *map(str, args)], capture_output=True, text=True)
    if result.returncode != 0:
        raise AssertionError(f"{script} exited {result.returncode}:\n{result.stderr}")
    return result


class Examples(unittest.TestCase):
    def test_track_video_plots_the_coefficients(self):
        video = support.shared("video/talking-face.mp4")
        avatar = support.shared("avatars/ict-face/ict-face.glb")
        with tempfile.TemporaryDirectory() as tmp:
            plot = pathlib.Path(tmp) / "plot.png"
            result = run_example("track_video.py", video, "--avatar", avatar, "--frames", 30, "--plot", plot,
                                 "--no-matplotlib")
            self.assertIn("30 frames, 30 tracked", result.stderr)
            image = cv2.imread(str(plot))
            self.assertIsNotNone(image)
            self.assertEqual(image.shape, (400, 1000, 3))

    def test_live_loop_animates_each_frame(self):
        video = support.shared("video/talking-face.mp4")
        avatar = support.shared("avatars/ict-face/ict-face.glb")
        result = run_example("live_camera.py", "--video", video, "--avatar", avatar, "--frames", 10, "--no-window")
        lines = result.stdout.splitlines()
        self.assertEqual(len(lines), 10)
        for line in lines:
            self.assertIn("jawOpen=", line)


if __name__ == "__main__":
    unittest.main()
