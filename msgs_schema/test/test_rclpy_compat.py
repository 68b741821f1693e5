"""msgs_schema.rclpy_compat: the version check, the per-node state, and the fallbacks where an
rclpy internal is missing (a stand-in object without it)."""
from __future__ import annotations

import gc

import pytest

from msgs_schema import rclpy_compat


def test_check_is_silent_on_the_tested_version_and_names_both_otherwise(monkeypatch):
    installed = rclpy_compat.rclpy_version()
    assert installed is not None
    monkeypatch.setattr(rclpy_compat, "TESTED_RCLPY", installed)
    assert rclpy_compat.check() is None
    monkeypatch.setattr(rclpy_compat, "TESTED_RCLPY", "1.0.0")
    warning = rclpy_compat.check()
    assert installed in warning and "1.0.0" in warning and "fallbacks" in warning


class Bare:
    """An object with none of the rclpy internals."""


def test_node_state_is_one_per_node_and_goes_with_it():
    a, b = Bare(), Bare()
    first, new = rclpy_compat.node_state(a, "specs", dict)
    assert new and first == {}
    again, new = rclpy_compat.node_state(a, "specs", dict)
    assert again is first and not new
    other, new = rclpy_compat.node_state(b, "specs", dict)
    assert new and other is not first
    gc.collect()  # nodes of earlier tests in this process (colcon test runs them all in one)
    size = len(rclpy_compat._per_node)
    del a
    gc.collect()
    assert len(rclpy_compat._per_node) == size - 1


def test_fallbacks_where_an_internal_is_missing():
    assert rclpy_compat.parameter_overrides(Bare()) == {}
    assert rclpy_compat.take(Bare()) is None
    with pytest.raises(RuntimeError, match="_callback_type"):
        rclpy_compat.with_message_info(Bare())
    with pytest.raises(RuntimeError, match="_parameter_event_publisher"):
        rclpy_compat.parameter_event_publisher(Bare())
