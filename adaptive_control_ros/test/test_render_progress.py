"""render's progress line on a terminal: frames done of the total and the ETA from the mean
time per frame so far, rewritten at most every ``every`` wall seconds and after the last frame."""
import io

from adaptive_control_ros.watching.render import progress_text, with_progress


def test_progress_text_eta_is_the_mean_frame_time_times_the_frames_left():
    assert progress_text(0, 1800, 0.0) == "render: 0/1800 frames (0 %)  ETA -"
    assert progress_text(120, 1800, 6.0) == "render: 120/1800 frames (6 %)  ETA 84 s"
    assert progress_text(1800, 1800, 90.0) == "render: 1800/1800 frames (100 %)  ETA 0 s"


def test_with_progress_rewrites_one_line_at_most_every_period():
    ticks = iter([0.0, 0.1, 0.2, 0.6, 0.7, 1.3])  # start, then after each of 5 frames
    stream = io.StringIO()
    images = list(with_progress(iter(range(5)), 5, stream, clock=lambda: next(ticks), every=0.5))
    assert images == [0, 1, 2, 3, 4]
    lines = stream.getvalue().split("\r")[1:]
    # after frame 3 (0.6 s), after frame 5 (1.3 s, the last); not after 1, 2 or 4
    assert [line.replace("\x1b[K", "") for line in lines] == [
        "render: 3/5 frames (60 %)  ETA 0 s", "render: 5/5 frames (100 %)  ETA 0 s\n"]
