"""The notebook-style example runs headless (skipped where matplotlib is not installed, as in CI)."""

import subprocess
import sys

import pytest

from conftest import PYTHON_DIR


def test_calibrate_and_plot_writes_a_png(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "residuals.png"
    done = subprocess.run(
        [sys.executable, str(PYTHON_DIR / "examples" / "calibrate_and_plot.py"), "--out", str(out)],
        cwd=tmp_path, capture_output=True, text=True,
    )
    assert done.returncode == 0, done.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "main: TCP =" in done.stdout
