"""The playback page: its title names the run, and it opens with the camera placed."""

import tempfile
import unittest
from pathlib import Path

from r2_drake.io.meshcat_recording import frame_camera, headless_meshcat, sets_camera, write_html


class PlaybackPageTest(unittest.TestCase):
    def test_title_and_camera(self):
        meshcat = headless_meshcat()
        with tempfile.TemporaryDirectory() as out:
            plain = write_html(meshcat, Path(out) / "plain.html").read_text()
            self.assertFalse(sets_camera(plain))  # Meshcat's default view
            self.assertIn("<title>Drake MeshCat</title>", plain)
            frame_camera(meshcat, [1.0, 0.0, 1.2])
            page = write_html(meshcat, Path(out) / "run.html", title="climb <2 steps>")
            html = page.read_text()
        self.assertTrue(sets_camera(html))
        self.assertIn("<title>climb &lt;2 steps&gt; (r2_drake, Drake MeshCat)</title>", html)


if __name__ == "__main__":
    unittest.main()
