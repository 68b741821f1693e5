"""The runner's sample times are the nodes' stamps, read as every node reads them."""
import numpy as np

from adaptive_control_ros.runner import stamp_times
from msgs_schema.layouts import stamp_seconds
from msgs_schema.lockstep import ns_seconds


class _Time:
    def __init__(self, ns):
        self.sec, self.nanosec = divmod(ns, 1_000_000_000)


def test_stamp_times_are_the_stamps_as_the_nodes_read_them():
    for period in (1e-3, 2e-3, 5e-4):
        period_ns = int(round(period * 1e9))
        t = stamp_times(7, 30000, period)
        stamps = [(7 + k) * period_ns for k in range(30000)]
        np.testing.assert_array_equal(t, [ns_seconds(s) for s in stamps])
        np.testing.assert_array_equal(t[::997], [stamp_seconds(_Time(s)) for s in stamps[::997]])
        # k T in floating point is not that float at a share of the steps: the reason for it
        assert np.mean(t != (7 + np.arange(30000)) * period) > 0.05
