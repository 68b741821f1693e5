"""render: a video (mp4) or GIF of a recorded run, rendered offscreen by MuJoCo (no rclpy).

The robot is the MJCF model the bag's plant ran (its ``model`` parameter, which the recorder's
parameter snapshot holds), posed at the bag's joint states: frame k shows the last state with
stamp <= t0 + k / fps (sample and hold), k = 0 .. round(duration fps) - 1, so a video of
``duration x fps`` frames plays in sim time. Drawn over it: the reference path (green, the
whole run) and the achieved path (blue, up to the frame's time) of the robot's tool point: the
``tool`` site (arm3), the ``payload`` body (TR-robot), or the XY-tables' end effector of their
MJCF comments, x = rx phi1, y = ry phi3 (flexible: x = rx (phi1 + phi2)/2 - y sin(theta),
y = ry phi3 cos(theta), theta = rx (phi1 - phi2) / b, b = 1 m), marked by a yellow sphere.

``MUJOCO_GL`` selects MuJoCo's OpenGL back end when mujoco is first imported: this module sets
``egl`` (headless) unless the caller chose another. MP4 is H.264 (yuv420p) through the ffmpeg
binary that imageio-ffmpeg ships; GIF is written by Pillow (frame delays in 10 ms units).
On a terminal the frames done and the ETA are shown on one line of stderr as they are rendered.
Ctrl-C ends it with exit code 130 and leaves OUT as it was.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator, Optional, Sequence

_GL_BEFORE = None if "mujoco" not in sys.modules else os.environ.get("MUJOCO_GL", "")
"""MUJOCO_GL as it was when mujoco was imported before this module (None: imported here)."""
os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from msgs_schema import topics  # noqa: E402
from msgs_schema.mujoco_model import mujoco_model  # noqa: E402

from ..recording.bag_reader import Bag, read_bag, seconds_array_ns  # noqa: E402

REFERENCE_RGBA = np.array([0.1, 0.7, 0.2, 1.0], dtype=np.float32)
ACHIEVED_RGBA = np.array([0.15, 0.35, 0.95, 1.0], dtype=np.float32)
MARKER_RGBA = np.array([1.0, 0.85, 0.0, 1.0], dtype=np.float32)
REFERENCE_RADIUS, ACHIEVED_RADIUS = 0.004, 0.006
"""Radii (m) of the capsules the paths are drawn with (software OpenGL draws lines 1 pixel
wide whatever the width asked); the achieved path covers the reference where they agree."""
MAX_PATH_SEGMENTS = 150
"""Segments per drawn path at most (the points are thinned evenly)."""
XY_WHEEL_RADIUS = 0.01
"""rx = ry (m) of the XY-tables (their MJCF comments; the trajectory's ``wheel_radius``)."""
XY_SKEW_BASE = 1.0
"""b (m): the flexible table's y slideway skews by theta = rx (phi1 - phi2) / b."""


class RenderError(ValueError):
    """The bag or the options do not allow a render (the message says what is missing)."""


@dataclass
class Recording:
    """What a render needs from a bag: the model, the joint states and the reference."""

    model: str
    joint_names: tuple[str, ...]
    t: np.ndarray            # (N,) sim time of each joint state, s, increasing
    position: np.ndarray     # (N, n)
    reference_t: np.ndarray  # (M,)
    reference: np.ndarray    # (M, len(reference_joints)), (0, 0) when the bag has none
    reference_joints: tuple[str, ...] = ()

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])


def node_model(bag: Bag, node: str = "/plant") -> Optional[str]:
    """The ``model`` parameter of a node of the bag (its parameter snapshot)."""
    for record in bag.parameter_events():
        if record.node == node and record.name == "model" and record.kind != "deleted":
            return str(record.value)
    return None


def model_joints(model: str) -> tuple[str, ...]:
    """Joint names of an MJCF model in joint order (the order of q and of a reference)."""
    m = mujoco_model(model)
    return tuple(m.joint(i).name for i in range(m.njnt))


def recording_from_bag(path: Path | str, model: Optional[str] = None) -> Recording:
    """The joint states (one per stamp: the last received), the reference and the model."""
    bag = read_bag(path)
    model = model or node_model(bag)
    if model is None:
        raise RenderError(f"{path}: no /plant 'model' parameter in the bag; give --model NAME")
    if topics.JOINT_STATES not in bag.types or bag.counts.get(topics.JOINT_STATES, 0) == 0:
        raise RenderError(f"{path}: no {topics.JOINT_STATES} messages to render")
    js = bag.joint_states()
    # a re-announced state repeats a stamp: keep the last of each, in stamp order
    ns = seconds_array_ns(js.t)
    order = np.argsort(ns, kind="stable")
    keep = np.r_[ns[order][1:] != ns[order][:-1], True]
    rows = order[keep]
    if topics.REFERENCE in bag.types and bag.counts.get(topics.REFERENCE, 0):
        ref = bag.arrays(topics.REFERENCE)
        ref_t, ref_q = ref.t, ref.fields["position"]
        ref_order = np.argsort(ref_t, kind="stable")
        ref_t, ref_q = ref_t[ref_order], ref_q[ref_order]
        # the reference is in the joint order of the trajectory's model (the rigid table's for
        # the flexible one, whose phi2 then follows the achieved phi2)
        ref_joints = model_joints(node_model(bag, "/trajectory") or model)
        if len(ref_joints) != ref_q.shape[1]:
            ref_t, ref_q, ref_joints = np.zeros(0), np.zeros((0, 0)), ()
    else:
        ref_t, ref_q, ref_joints = np.zeros(0), np.zeros((0, 0)), ()
    return Recording(model, js.names, js.t[rows], js.position[rows], ref_t, ref_q, ref_joints)


def tool_point_function(model: mujoco.MjModel) -> tuple[Callable, bool]:
    """f(data) -> the tool point (3,) after mj_kinematics, and whether to mark it (no body
    or site of the model sits there)."""
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool")
    if site >= 0:
        return (lambda d: d.site_xpos[site].copy()), False
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "payload")
    if body >= 0:
        return (lambda d: d.xpos[body].copy()), False
    joints = {model.joint(i).name: model.jnt_qposadr[i] for i in range(model.njnt)}
    rx = ry = XY_WHEEL_RADIUS
    if model.nq == 3 and {"phi1", "phi2", "phi3"} <= joints.keys():
        i1, i2, i3 = joints["phi1"], joints["phi2"], joints["phi3"]

        def flexible(d):
            theta = rx * (d.qpos[i1] - d.qpos[i2]) / XY_SKEW_BASE
            y = ry * d.qpos[i3] * np.cos(theta)
            return np.array([rx * (d.qpos[i1] + d.qpos[i2]) / 2 - y * np.sin(theta), y, 0.0])
        return flexible, True
    if {"phi1", "phi3"} <= joints.keys():
        i1, i3 = joints["phi1"], joints["phi3"]
        return (lambda d: np.array([rx * d.qpos[i1], ry * d.qpos[i3], 0.0])), True
    last = model.nbody - 1  # any other MJCF: the origin of its last body
    return (lambda d: d.xpos[last].copy()), False


class RunRenderer:
    """Offscreen renders of one model at given joint positions, with the paths drawn."""

    def __init__(self, recording: Recording, width: int = 640, height: int = 480,
                 paths: bool = True):
        self.recording = recording
        self.model = mujoco_model(recording.model)
        m = self.model
        joints = [m.joint(i).name for i in range(m.njnt)]
        missing = [j for j in joints if j not in recording.joint_names]
        if missing:
            raise RenderError(f"model {recording.model} has joints {missing} that the bag's "
                              f"joint states {list(recording.joint_names)} lack")
        self._columns = [recording.joint_names.index(j) for j in joints]
        self._qpos_adr = m.jnt_qposadr.copy()
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, width)
        m.vis.global_.offheight = max(m.vis.global_.offheight, height)
        self.data = mujoco.MjData(m)
        try:
            self.renderer = mujoco.Renderer(m, height=height, width=width)
        except mujoco.FatalError as err:
            when = (f"mujoco was imported with MUJOCO_GL={_GL_BEFORE!r} before this module"
                    if _GL_BEFORE is not None else f"MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}")
            raise RenderError(f"no OpenGL context for offscreen rendering ({err}); {when}: set "
                              "MUJOCO_GL=egl (or osmesa) before mujoco is imported") from err
        # shadows and reflections cost 4x the render time with software OpenGL (llvmpipe)
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        self.tool_point, self.mark_tool = tool_point_function(m)
        self.achieved = self._tool_path(recording.position)
        self.reference = self._tool_path(self._reference_positions())
        self.paths = paths
        # thinning fixed per path, so that the growing achieved path keeps its points
        self._step = [max(1, int(np.ceil((len(p) - 1) / MAX_PATH_SEGMENTS)))
                      for p in (self.reference, self.achieved)]
        self.camera = self.fit_camera()

    def set_state(self, q_bag_order: np.ndarray) -> None:
        """Pose the model at joint positions given in the bag's joint order."""
        self.data.qpos[self._qpos_adr] = np.asarray(q_bag_order)[self._columns]
        mujoco.mj_kinematics(self.model, self.data)

    def _reference_positions(self) -> np.ndarray:
        """The reference as joint positions in the bag's order; a joint the reference lacks
        takes the achieved position of the same time."""
        rec = self.recording
        shared = [j for j in rec.reference_joints if j in rec.joint_names]
        if not rec.reference.shape[0] or not shared:
            return np.zeros((0, len(rec.joint_names)))
        q = rec.position[state_index(rec, rec.reference_t)].copy()
        for j in shared:
            q[:, rec.joint_names.index(j)] = rec.reference[:, rec.reference_joints.index(j)]
        return q

    def _tool_path(self, q: np.ndarray) -> np.ndarray:
        points = np.zeros((q.shape[0], 3))
        for i, row in enumerate(q):
            self.set_state(row)
            points[i] = self.tool_point(self.data)
        return points

    def fit_camera(self) -> mujoco.MjvCamera:
        """A free camera looking at the box that holds the moving bodies and both paths over the
        run, drawn or not (planar robots from 60 degrees above the plane, the arm from 30)."""
        rec = self.recording
        samples = np.linspace(0, len(rec.t) - 1, min(len(rec.t), 50)).astype(int)
        points = [self.achieved, self.reference]
        for i in samples:
            self.set_state(rec.position[i])
            points.append(self.data.xpos[1:].copy())
        cloud = np.vstack([p for p in points if len(p)])
        low, high = cloud.min(axis=0), cloud.max(axis=0)
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = (low + high) / 2
        half = max(float(np.linalg.norm(high - low)) / 2, 0.4)
        cam.distance = 1.6 * half / np.tan(np.radians(self.model.vis.global_.fovy / 2))
        planar = np.ptp(cloud[:, 2]) < 0.25 * max(np.ptp(cloud[:, 0]), np.ptp(cloud[:, 1]))
        cam.elevation = -60.0 if planar else -30.0
        cam.azimuth = 90.0 if planar else 135.0
        return cam

    def frame(self, q_bag_order: np.ndarray, t: float) -> np.ndarray:
        """(height, width, 3) uint8 image of the state q at sim time t."""
        self.set_state(q_bag_order)
        mujoco.mj_forward(self.model, self.data)
        self.renderer.update_scene(self.data, camera=self.camera)
        if self.paths:
            scene = self.renderer.scene
            self._polyline(scene, self.reference, REFERENCE_RGBA, REFERENCE_RADIUS, self._step[0])
            upto = int(np.searchsorted(seconds_array_ns(self.recording.t), seconds_array_ns(t), side="right"))
            self._polyline(scene, self.achieved[:upto], ACHIEVED_RGBA, ACHIEVED_RADIUS,
                           self._step[1])
            if self.mark_tool:
                self._add(scene, mujoco.mjtGeom.mjGEOM_SPHERE, [0.02, 0, 0],
                          self.tool_point(self.data), MARKER_RGBA)
        return self.renderer.render()

    @staticmethod
    def _add(scene, kind, size, pos, rgba) -> Optional[mujoco.MjvGeom]:
        if scene.ngeom >= scene.maxgeom:
            return None
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, kind, np.asarray(size, float), np.asarray(pos, float),
                            np.eye(3).ravel(), rgba)
        scene.ngeom += 1
        return geom

    def _polyline(self, scene, points: np.ndarray, rgba, radius: float, step: int) -> None:
        """Capsules through every ``step``-th point and the last."""
        if len(points) < 2:
            return
        pts = points[::step] if (len(points) - 1) % step == 0 else np.vstack([points[::step], points[-1:]])
        for a, b in zip(pts[:-1], pts[1:]):
            if np.allclose(a, b):
                continue
            geom = self._add(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), rgba)
            if geom is None:
                return
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, radius, a, b)

    def close(self) -> None:
        self.renderer.close()


def frame_times(recording: Recording, fps: float) -> np.ndarray:
    """t0 + k / fps, k = 0 .. round(duration fps) - 1 (at least one frame)."""
    count = max(1, int(round(recording.duration * fps)))
    return recording.t[0] + np.arange(count) / fps


def state_index(recording: Recording, times: np.ndarray) -> np.ndarray:
    """Index of the last joint state with stamp <= each time (sample and hold)."""
    i = np.searchsorted(seconds_array_ns(recording.t), seconds_array_ns(times), side="right") - 1
    return np.maximum(i, 0)


def frames(recording: Recording, fps: float = 30.0, width: int = 640, height: int = 480,
           paths: bool = True) -> Iterator[np.ndarray]:
    """The video's frames, one per ``frame_times``."""
    view = RunRenderer(recording, width, height, paths=paths)
    try:
        times = frame_times(recording, fps)
        for t, i in zip(times, state_index(recording, times)):
            yield view.frame(recording.position[i], t)
    finally:
        view.close()


def progress_text(done: int, total: int, elapsed: float) -> str:
    """``render: 120/1800 frames (7 %)  ETA 85 s``: ETA = elapsed / done x (total - done)."""
    eta = f"{elapsed / done * (total - done):.0f} s" if done else "-"
    return f"render: {done}/{total} frames ({100 * done // max(total, 1)} %)  ETA {eta}"


def with_progress(images: Iterator[np.ndarray], total: int, stream,
                  clock: Callable[[], float] = time.monotonic,
                  every: float = 0.5) -> Iterator[np.ndarray]:
    """``images``, rewriting one ``progress_text`` line on ``stream`` (a terminal) at most every
    ``every`` wall seconds and after the last frame."""
    start = last = clock()
    done = 0
    for image in images:
        yield image
        done += 1
        now = clock()
        if now - last >= every or done == total:
            last = now
            stream.write("\r" + progress_text(done, total, now - start) + "\x1b[K")
            stream.flush()
    stream.write("\n")
    stream.flush()


def write_video(images: Iterator[np.ndarray], out: Path, fps: float, width: int, height: int) -> int:
    """Write mp4 (streamed to ffmpeg) or GIF; returns the number of frames written."""
    count = 0
    if out.suffix.lower() == ".mp4":
        import imageio_ffmpeg

        writer = imageio_ffmpeg.write_frames(str(out), (width, height), fps=fps, codec="libx264",
                                             pix_fmt_out="yuv420p", macro_block_size=2,
                                             output_params=["-crf", "20"])
        writer.send(None)
        try:
            for image in images:
                writer.send(np.ascontiguousarray(image))
                count += 1
        finally:
            writer.close()
        return count
    from PIL import Image

    pictures = [Image.fromarray(image) for image in images]
    pictures[0].save(out, save_all=True, append_images=pictures[1:], loop=0,
                     duration=int(round(1000.0 / fps)), optimize=False)
    return len(pictures)


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size {text!r} is not WIDTHxHEIGHT (e.g. 640x480)") from None
    if not (16 <= width <= 4096 and 16 <= height <= 4096):
        raise argparse.ArgumentTypeError(f"size {text!r}: width and height must be 16 to 4096")
    return width, height


def parse_args(argv: Optional[Sequence[str]]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="render", description=__doc__.splitlines()[0])
    p.add_argument("bag", type=Path, help="rosbag2 directory of the run")
    p.add_argument("out", type=Path, help="output file, .mp4 or .gif")
    p.add_argument("--fps", type=float, default=30.0, help="frames per sim second (default 30)")
    p.add_argument("--size", type=_size, default=(640, 480), help="WIDTHxHEIGHT (default 640x480)")
    p.add_argument("--model", help="the MJCF model (name or file) when the bag does not record it")
    p.add_argument("--no-paths", action="store_true", help="draw the robot only")
    args = p.parse_args(argv)
    if args.out.suffix.lower() not in (".mp4", ".gif"):
        p.error(f"output {args.out}: the name must end in .mp4 or .gif")
    if not 0 < args.fps <= 240:
        p.error(f"--fps {args.fps}: must be in (0, 240]")
    if args.out.suffix.lower() == ".mp4" and any(v % 2 for v in args.size):
        p.error(f"--size {args.size[0]}x{args.size[1]}: H.264 (yuv420p) needs even width and height")
    return args


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = parse_args(argv)
    try:
        recording = recording_from_bag(args.bag, args.model)
    except (RenderError, FileNotFoundError) as err:
        print(f"render: {err}", file=sys.stderr)
        return 1
    width, height = args.size
    args.out.parent.mkdir(parents=True, exist_ok=True)
    # written beside OUT and renamed at the end: a failed render leaves an existing OUT as it was
    partial = args.out.with_name(f".{args.out.stem}.partial{args.out.suffix}")
    try:
        images = frames(recording, args.fps, width, height, not args.no_paths)
        if sys.stderr.isatty():  # frames done and ETA, on one line
            images = with_progress(images, len(frame_times(recording, args.fps)), sys.stderr)
        count = write_video(images, partial, args.fps, width, height)
        partial.replace(args.out)
    except RenderError as err:
        print(f"render: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # Ctrl-C: the frames so far are lost, OUT is as it was
        print(f"\nrender: interrupted, {args.out} not written", file=sys.stderr)
        return 130
    finally:
        partial.unlink(missing_ok=True)
    print(f"render: {args.out}: {count} frames at {args.fps:g} fps, {recording.duration:.3f} s "
          f"sim of {recording.model}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
