"""analyze's figures keep every run visible where the lines coincide (the demo's indirect and
composite errors lie on each other): two identical runs overlaid leave the first run's colour
showing over most of the length it has when drawn alone."""
from types import SimpleNamespace

import numpy as np
from matplotlib.colors import to_rgb
from matplotlib.image import imread

from adaptive_control_ros.recording.analysis import _figure, run_styles

T = np.linspace(0.0, 10.0, 2000)
VALUES = np.column_stack([np.exp(-T) * np.sin(3 * T), np.exp(-0.5 * T) * np.cos(2 * T)])


def _pixels(path, colour: str) -> int:
    image = imread(path)[..., :3]
    return int(np.sum(np.all(np.abs(image - np.array(to_rgb(colour))) < 0.08, axis=-1)))


def test_identical_runs_both_show(tmp_path):
    runs = [SimpleNamespace(label="indirect"), SimpleNamespace(label="composite")]
    _figure(runs[:1], lambda r: (T, VALUES), ["e1", "e2"], "alone", tmp_path / "alone.png")
    _figure(runs, lambda r: (T, VALUES), ["e1", "e2"], "overlaid", tmp_path / "both.png")
    alone = _pixels(tmp_path / "alone.png", "C0")
    both = {c: _pixels(tmp_path / "both.png", c) for c in ("C0", "C1")}
    print(f"first run's pixels: alone {alone}, under the second {both['C0']}; second {both['C1']}")
    # with equal solid lines (before) the first run left 0 pixels of 1521 drawn alone
    assert both["C0"] >= 0.25 * alone and both["C1"] >= 0.15 * alone


def test_styles_differ_and_markers_are_staggered():
    styles = run_styles(3, 1200)
    assert len({(s["linestyle"], s["marker"]) for s in styles}) == 3
    assert [s["markevery"] for s in styles] == [(0, 100), (33, 100), (66, 100)]
    widths = [s["linewidth"] for s in styles]
    assert widths == sorted(widths, reverse=True)
