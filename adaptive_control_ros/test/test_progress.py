"""progress.Progress: RTF and ETA from (wall, sim) samples over a window, and the status line."""
import pytest

from adaptive_control_ros.watching.progress import BAR_WIDTH, Progress


def test_rtf_and_eta_over_the_window():
    p = Progress(duration=6.0, window=2.0)
    assert p.rtf() is None and p.eta() is None
    for wall, sim in [(0.0, 0.0), (1.0, 0.5), (2.0, 1.0), (3.0, 2.0), (4.0, 3.0)]:
        p.add(wall, sim)
    # samples of the last 2 wall seconds: (2, 1.0) .. (4, 3.0)
    assert p.samples[0] == (2.0, 1.0)
    assert p.rtf() == pytest.approx(1.0)
    assert p.eta() == pytest.approx(3.0)
    p.add(5.0, 3.0)  # stalled for a second: over (3, 2.0) .. (5, 3.0) the rate halves
    assert p.rtf() == pytest.approx(0.5) and p.eta() == pytest.approx(6.0)


def test_status_line_with_and_without_bar():
    p = Progress(duration=4.0)
    p.add(0.0, 0.0)
    assert p.line("case") == "case  0.000/4.000 s sim (0 %)  RTF -  ETA -"
    p.add(2.0, 1.0)
    plain = p.line("case")
    assert plain == "case  1.000/4.000 s sim (25 %)  RTF 0.5  ETA 6.0 s"
    bar = p.line("case", bar=True)
    assert f"[{'#' * (BAR_WIDTH // 4)}{'.' * (BAR_WIDTH - BAR_WIDTH // 4)}]" in bar
    with pytest.raises(ValueError, match="duration must be > 0"):
        Progress(0.0)
