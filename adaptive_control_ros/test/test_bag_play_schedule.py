"""bag_tool's playback schedule (``recording.bag_tool.paced``) on a fake steady clock: each
recorded message goes at start + t_i / rate and never before, a late one goes at once while the
next keep their recorded times, and a stop ends the wait within one 0.1 s sleep."""
from adaptive_control_ros.recording.bag_tool import paced

OFFSETS = [0.0, 0.001, 0.0035, 0.25, 0.2501, 1.75]


class FakeClock:
    """A steady clock that moves only when slept on (or pushed, as a slow publish would)."""

    def __init__(self, now: float):
        self.now = now

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        assert 0 < seconds <= 0.1
        self.now += seconds


def _handed_out(rate: float, start: float = 100.0, slow_publish: dict | None = None):
    clock, times = FakeClock(start), []
    items = [(f"c{i}", t, f"m{i}".encode()) for i, t in enumerate(OFFSETS)]
    for i, (connection, data) in enumerate(paced(items, rate, start, [], clock, clock.sleep)):
        assert (connection, data) == (f"c{i}", f"m{i}".encode())
        times.append(clock.now - start)
        clock.now += (slow_publish or {}).get(i, 0.0)
    return times


def test_each_message_goes_at_its_recorded_time_scaled_by_the_rate():
    for rate in (1.0, 2.0, 0.5):
        times = _handed_out(rate)
        assert len(times) == len(OFFSETS)
        for got, offset in zip(times, OFFSETS):
            assert abs(got - offset / rate) < 1e-9, (rate, got, offset)


def test_a_late_message_goes_at_once_and_the_next_keep_their_times():
    times = _handed_out(1.0, slow_publish={1: 0.3})  # publishing message 1 took 0.3 s
    assert abs(times[2] - 0.301) < 1e-9 and abs(times[3] - 0.301) < 1e-9  # both overdue: at once
    assert abs(times[4] - 0.301) < 1e-9  # still overdue
    assert abs(times[5] - 1.75) < 1e-9  # back on the recorded schedule


def test_a_stop_ends_the_wait_within_one_sleep():
    stop, clock = [], FakeClock(0.0)

    def sleep(seconds):
        clock.sleep(seconds)
        if clock.now > 0.5:
            stop.append(True)  # Ctrl-C while waiting for the message due at 1.75 s

    items = [("c", t, b"") for t in OFFSETS]
    handed = list(paced(items, 1.0, 0.0, stop, clock, sleep))
    assert len(handed) == 5 and 0.5 < clock.now <= 0.6
