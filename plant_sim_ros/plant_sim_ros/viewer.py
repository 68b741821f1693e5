"""MuJoCo's passive viewer window on a plant (no rclpy): ``plant_node -p viewer:=true``.

``open_viewer`` opens ``mujoco.viewer.launch_passive`` on the plant's model and data where a
display exists ($DISPLAY or $WAYLAND_DISPLAY) and returns None with the reason otherwise, so the
plant runs on without a window. ``PlantViewer.sync`` copies the state into the window at most
``max_rate`` times per wall second (the loop runs at hundreds of steps a second; the window
needs 30), and stops syncing once the user has closed the window. ``close`` asks the window
to exit and joins the viewer's thread (launch_passive runs it as a daemon thread: one still
rendering at interpreter exit crashed the process with SIGSEGV).
"""
from __future__ import annotations

import os
import threading
import time
from typing import Optional

import mujoco

MAX_RATE_HZ = 30.0


class PlantViewer:
    """A passive viewer window showing a plant's ``data``, synced at a bounded rate."""

    def __init__(self, handle, threads: list[threading.Thread], max_rate: float = MAX_RATE_HZ):
        self.handle = handle
        self._threads = threads
        self.min_interval = 1.0 / max_rate
        self._last = -float("inf")
        self.syncs = 0

    def sync(self) -> None:
        now = time.monotonic()
        if now - self._last < self.min_interval or not self.handle.is_running():
            return
        self._last = now
        self.handle.sync()
        self.syncs += 1

    def close(self, timeout: float = 5.0) -> None:
        self.handle.close()
        for thread in self._threads:
            thread.join(timeout)


def open_viewer(model: mujoco.MjModel, data: mujoco.MjData,
                max_rate: float = MAX_RATE_HZ) -> tuple[Optional[PlantViewer], str]:
    """(viewer, "") or (None, why there is no window)."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return None, "no display (DISPLAY is not set): no viewer window, the plant runs on"
    try:
        import mujoco.viewer

        before = set(threading.enumerate())
        handle = mujoco.viewer.launch_passive(model, data, show_left_ui=False,
                                              show_right_ui=False)
        threads = [t for t in threading.enumerate() if t not in before]
    except Exception as err:  # glfw/OpenGL failures come as several exception types
        return None, f"cannot open the viewer on {os.environ.get('DISPLAY')}: {err}; the plant runs on"
    return PlantViewer(handle, threads, max_rate), ""
