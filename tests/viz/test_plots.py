"""The figures of viz/plots.py: real pictures, written atomically."""

from __future__ import annotations

import numpy as np
from matplotlib.image import imread

from pedexo.gait import compare_to_normative
from pedexo.viz import plot_normative

from ..conftest import default_gait


def test_normative_figure_is_a_picture_with_six_panels_of_content(tmp_path):
    comparison = compare_to_normative(default_gait(8))
    path = plot_normative(comparison, tmp_path / "normative.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = imread(path)
    assert image.shape[0] > 600 and image.shape[1] > 800
    coloured = np.abs(image[..., 0] - image[..., 2]) > 0.3  # the gait's blue and orange lines
    assert coloured.mean() > 0.002
    assert comparison.plot(tmp_path / "again.png").stat().st_size > 10_000
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporaries
