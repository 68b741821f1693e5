"""DeadlineTicker: ticks on the grid t0 + k T of the clock it is polled with, once per poll past
a deadline, skipping and counting the grid points it passed over."""
import pytest

from msgs_schema.deadlines import DeadlineTicker


def test_ticks_once_per_period_on_the_grid():
    ticks = []
    # binary fractions, so that the grid is exact: T = 1/4, polled every 1/32 for 1.25
    ticker = DeadlineTicker(0.25, lambda: ticks.append(len(ticks)), now=10.0)
    fired = [10.0 + k / 32 for k in range(1, 41) if ticker.poll(10.0 + k / 32)]
    assert fired == [10.25, 10.5, 10.75, 11.0, 11.25]
    assert ticks == [0, 1, 2, 3, 4] and ticker.ticks == 5 and ticker.missed == 0


def test_a_late_poll_ticks_once_and_skips_the_missed_deadlines():
    ticker = DeadlineTicker(0.25, lambda: None, now=0.0)
    assert not ticker.poll(0.125)
    assert ticker.poll(1.125)  # deadlines 0.25, 0.5, 0.75, 1.0 passed: one tick, three skipped
    assert (ticker.ticks, ticker.missed) == (1, 3)
    assert ticker.deadline == 1.25  # still on the grid
    assert not ticker.poll(1.2) and ticker.poll(1.25)
    assert (ticker.ticks, ticker.missed) == (2, 3)


def test_start_moves_the_grid():
    ticker = DeadlineTicker(0.5, lambda: None, now=0.0)
    ticker.start(100.0)  # the loop starts later than the node was made: nothing counted missed
    assert not ticker.poll(100.4) and ticker.poll(100.5) and ticker.missed == 0


@pytest.mark.parametrize("period", [0.0, -1e-3, float("nan")])
def test_a_period_not_positive_is_refused(period):
    with pytest.raises(ValueError, match="period must be > 0"):
        DeadlineTicker(period, lambda: None)

