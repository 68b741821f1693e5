"""The robot as a Foxglove 3-D scene (no rclpy): the MJCF's geoms at the poses of a joint state.

``RobotScene(model)`` loads the model the plant runs (``msgs_schema.mujoco_model``: a name of
``msgs_schema.robot_descriptions`` or an MJCF or URDF path). ``pose(names, positions)`` writes the named joints' positions into ``qpos`` and runs
``mj_kinematics``: every body's and geom's world pose follows (forward kinematics, no dynamics).
``primitives()`` lists what is drawn, in the world frame:

- each geom as its Foxglove primitive: box -> cube (size 2 x half-sizes), sphere and ellipsoid ->
  sphere (2 x radii), cylinder -> cylinder (diameter 2 r, height 2 x half-length, along the geom's
  z), capsule -> that cylinder and a sphere at each end, plane -> a 1 mm thin cube (an infinite
  plane 4 m wide); colour from the geom's material, else its rgba;
- each visible mesh geom (a URDF's links) as a triangle list in a frame of its own,
  ``mesh/<geom>``: the triangles are sent once in a while (``mesh_entities``; 5,328 on the UR5,
  2,364 on the Panda), the frames' poses at every update (``frame_transforms``, a
  ``foxglove.FrameTransforms`` of world -> ``mesh/<geom>``), so a pose costs bytes per link,
  not per triangle;
- the kinematic skeleton: a line from each body's parent origin to its origin and a small sphere
  at each body origin, so a model of inertials only (no geom) still shows its links;
- the tip: the model's first site (arm3's ``tool``), else the origin of its last body (the
  payload of the TR-robot), whose paths at the reference and at the achieved joint positions
  ``PathTrail`` keeps (the XY-tables model their wheels only: their tip stays put).

``scene_update`` turns it into a ``foxglove.messages.SceneUpdate``: one entity ``robot`` (replaced
at each update) and, when asked, one ``paths`` entity (reference path in green, achieved path in
orange).
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Sequence

import mujoco
import numpy as np

from msgs_schema.mujoco_model import mujoco_model
from msgs_schema.robot_descriptions import model_path

FRAME = "world"
PLANE_HALF_WIDTH = 2.0
"""Half-width drawn for an infinite MJCF plane (size 0) [m]."""
PLANE_THICKNESS = 1e-3
JOINT_MARK_DIAMETER = 0.03
SKELETON_COLOR = (0.8, 0.8, 0.8, 1.0)
REFERENCE_COLOR = (0.1, 0.8, 0.2, 1.0)
ACHIEVED_COLOR = (1.0, 0.55, 0.0, 1.0)
PATH_POINTS = 2000
"""Points kept per path (at the default 30 Hz, the last minute)."""


@dataclass(frozen=True)
class Primitive:
    """One drawn shape in the world frame: ``kind`` cube, sphere or cylinder, its centre, its
    orientation (quaternion w, x, y, z), its size along its own axes, its rgba."""

    kind: str
    position: tuple
    quaternion: tuple
    size: tuple
    rgba: tuple


def _quat(xmat: np.ndarray) -> tuple:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.asarray(xmat, dtype=float).reshape(9))
    return tuple(q.tolist())


class RobotScene:
    """Forward kinematics of one MJCF model and the primitives that draw it."""

    def __init__(self, model: str):
        self.path = model_path(model)
        self.model = mujoco_model(model)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.qpos_address = {}
        for j in range(m.njnt):
            if int(m.jnt_type[j]) in (int(mujoco.mjtJoint.mjJNT_HINGE),
                                      int(mujoco.mjtJoint.mjJNT_SLIDE)):
                self.qpos_address[mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)] = \
                    int(m.jnt_qposadr[j])
        self.tip_body = m.nbody - 1
        self.tip_site = 0 if m.nsite else None
        self.mesh_geoms = [g for g in range(m.ngeom)
                           if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH and m.geom_group[g] < 3]
        mujoco.mj_kinematics(m, self.data)

    def pose(self, names: Sequence[str], positions: Sequence[float]) -> None:
        """Put the named joints at ``positions`` (others keep theirs) and run mj_kinematics;
        names the model does not have are ignored."""
        for name, q in zip(names, positions):
            address = self.qpos_address.get(name)
            if address is not None:
                self.data.qpos[address] = q
        mujoco.mj_kinematics(self.model, self.data)

    def tip(self) -> np.ndarray:
        """World position of the tip (first site, else last body's origin) at the current pose."""
        if self.tip_site is not None:
            return self.data.site_xpos[self.tip_site].copy()
        return self.data.xpos[self.tip_body].copy()

    def tip_at(self, names: Sequence[str], positions: Sequence[float]) -> np.ndarray:
        """The tip at another joint position; the current pose is restored after."""
        saved = self.data.qpos.copy()
        self.pose(names, positions)
        tip = self.tip()
        self.data.qpos[:] = saved
        mujoco.mj_kinematics(self.model, self.data)
        return tip

    def _rgba(self, g: int) -> tuple:
        mat = self.model.geom_matid[g]
        rgba = self.model.mat_rgba[mat] if mat >= 0 else self.model.geom_rgba[g]
        return tuple(float(v) for v in rgba)

    def geom_primitives(self) -> list[Primitive]:
        m, d = self.model, self.data
        out = []
        for g in range(m.ngeom):
            kind, size = mujoco.mjtGeom(int(m.geom_type[g])), m.geom_size[g]
            pos, quat, rgba = tuple(d.geom_xpos[g].tolist()), _quat(d.geom_xmat[g]), self._rgba(g)
            if kind == mujoco.mjtGeom.mjGEOM_BOX:
                out.append(Primitive("cube", pos, quat, tuple((2 * size).tolist()), rgba))
            elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
                out.append(Primitive("sphere", pos, quat, (2 * size[0],) * 3, rgba))
            elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
                out.append(Primitive("sphere", pos, quat, tuple((2 * size).tolist()), rgba))
            elif kind in (mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_CAPSULE):
                radius, half = float(size[0]), float(size[1])
                out.append(Primitive("cylinder", pos, quat, (2 * radius, 2 * radius, 2 * half),
                                     rgba))
                if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
                    axis = d.geom_xmat[g].reshape(3, 3)[:, 2]
                    for end in (-1.0, 1.0):
                        centre = tuple((d.geom_xpos[g] + end * half * axis).tolist())
                        out.append(Primitive("sphere", centre, quat, (2 * radius,) * 3, rgba))
            elif kind == mujoco.mjtGeom.mjGEOM_PLANE:
                half = [s if s > 0 else PLANE_HALF_WIDTH for s in size[:2]]
                out.append(Primitive("cube", pos, quat,
                                     (2 * half[0], 2 * half[1], PLANE_THICKNESS), rgba))
        return out

    def mesh_frame(self, g: int) -> str:
        return f"mesh/{mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, g) or g}"

    def mesh_triangles(self, g: int) -> np.ndarray:
        """(faces, 3, 3) vertices of mesh geom ``g``'s triangles in the geom's frame."""
        m = self.model
        mesh = m.geom_dataid[g]
        vert = m.mesh_vert[m.mesh_vertadr[mesh]:m.mesh_vertadr[mesh] + m.mesh_vertnum[mesh]]
        face = m.mesh_face[m.mesh_faceadr[mesh]:m.mesh_faceadr[mesh] + m.mesh_facenum[mesh]]
        return vert[face]

    def mesh_poses(self) -> list[tuple[str, tuple, tuple]]:
        """(frame, world position, quaternion w x y z) of every mesh geom at the current pose."""
        d = self.data
        return [(self.mesh_frame(g), tuple(d.geom_xpos[g].tolist()), _quat(d.geom_xmat[g]))
                for g in self.mesh_geoms]

    def skeleton(self) -> tuple[list[tuple], list[Primitive]]:
        """Line segments (parent origin, body origin) and a sphere at each body origin."""
        m, d = self.model, self.data
        segments, marks = [], []
        for b in range(1, m.nbody):
            parent = m.body_parentid[b]
            segments.append((tuple(d.xpos[parent].tolist()), tuple(d.xpos[b].tolist())))
            marks.append(Primitive("sphere", tuple(d.xpos[b].tolist()), (1.0, 0.0, 0.0, 0.0),
                                   (JOINT_MARK_DIAMETER,) * 3, SKELETON_COLOR))
        return segments, marks


@dataclass
class PathTrail:
    """The last ``PATH_POINTS`` tip positions of one path (reference or achieved), in order of
    stamp; a stamp earlier than the last (a plant reset) starts the path again."""

    points: deque = field(default_factory=lambda: deque(maxlen=PATH_POINTS))
    last_stamp: float = -np.inf

    def add(self, stamp: float, point: np.ndarray) -> None:
        if stamp < self.last_stamp:
            self.points.clear()
        if stamp != self.last_stamp:
            self.points.append(tuple(float(v) for v in point))
        self.last_stamp = stamp


def _fox(kind_cls, p: Primitive, messages):
    w, x, y, z = p.quaternion
    pose = messages.Pose(position=messages.Vector3(x=p.position[0], y=p.position[1],
                                                   z=p.position[2]),
                         orientation=messages.Quaternion(x=x, y=y, z=z, w=w))
    r, g, b, a = p.rgba
    return kind_cls(pose=pose, size=messages.Vector3(x=p.size[0], y=p.size[1], z=p.size[2]),
                    color=messages.Color(r=r, g=g, b=b, a=a))


def _line(points, rgba, messages, line_type):
    r, g, b, a = rgba
    return messages.LinePrimitive(
        type=line_type, thickness=2.0, scale_invariant=True,
        pose=messages.Pose(position=messages.Vector3(), orientation=messages.Quaternion(w=1.0)),
        points=[messages.Point3(x=p[0], y=p[1], z=p[2]) for p in points],
        color=messages.Color(r=r, g=g, b=b, a=a))


def frame_transforms(scene: RobotScene, stamp_ns: int):
    """The ``foxglove.messages.FrameTransforms`` world -> ``mesh/<geom>`` of the current pose."""
    from foxglove import messages

    stamp = messages.Timestamp(sec=stamp_ns // 1_000_000_000, nsec=stamp_ns % 1_000_000_000)
    return messages.FrameTransforms(transforms=[
        messages.FrameTransform(timestamp=stamp, parent_frame_id=FRAME, child_frame_id=frame,
                                translation=messages.Vector3(x=p[0], y=p[1], z=p[2]),
                                rotation=messages.Quaternion(w=q[0], x=q[1], y=q[2], z=q[3]))
        for frame, p, q in scene.mesh_poses()])


def mesh_entities(scene: RobotScene, stamp, messages) -> list:
    """One entity per mesh geom: its triangles in its own frame (``mesh/<geom>``)."""
    identity = messages.Pose(position=messages.Vector3(), orientation=messages.Quaternion(w=1.0))
    entities = []
    for g in scene.mesh_geoms:
        r, gr, b, a = scene._rgba(g)
        points = [messages.Point3(x=v[0], y=v[1], z=v[2])
                  for v in scene.mesh_triangles(g).reshape(-1, 3).tolist()]
        entities.append(messages.SceneEntity(
            timestamp=stamp, frame_id=scene.mesh_frame(g), id=scene.mesh_frame(g),
            triangles=[messages.TriangleListPrimitive(pose=identity, points=points,
                                                      color=messages.Color(r=r, g=gr, b=b, a=a))]))
    return entities


def scene_update(scene: RobotScene, stamp_ns: int, paths: tuple[PathTrail, PathTrail] | None):
    """The ``foxglove.messages.SceneUpdate`` of the current pose and, when ``paths`` (reference,
    achieved) are given, of both paths: an entity lives until replaced, so the paths (the bulk of
    the bytes: 2 x 2000 points) need not come with every pose; the mesh entities come with
    them, for the same reason (their frames move by ``frame_transforms``)."""
    from foxglove import messages

    kinds = {"cube": messages.CubePrimitive, "sphere": messages.SpherePrimitive,
             "cylinder": messages.CylinderPrimitive}
    stamp = messages.Timestamp(sec=stamp_ns // 1_000_000_000, nsec=stamp_ns % 1_000_000_000)
    drawn = {"cube": [], "sphere": [], "cylinder": []}
    segments, marks = scene.skeleton()
    for p in scene.geom_primitives() + marks:
        drawn[p.kind].append(_fox(kinds[p.kind], p, messages))
    bones = _line([end for seg in segments for end in seg], SKELETON_COLOR, messages,
                  messages.LinePrimitiveLineType.LineList)
    entities = [messages.SceneEntity(timestamp=stamp, frame_id=FRAME, id="robot",
                                     cubes=drawn["cube"], spheres=drawn["sphere"],
                                     cylinders=drawn["cylinder"], lines=[bones])]
    if paths is not None:
        strip = messages.LinePrimitiveLineType.LineStrip
        reference, achieved = paths
        entities.append(messages.SceneEntity(timestamp=stamp, frame_id=FRAME, id="paths", lines=[
            _line(reference.points, REFERENCE_COLOR, messages, strip),
            _line(achieved.points, ACHIEVED_COLOR, messages, strip)]))
        entities += mesh_entities(scene, stamp, messages)
    return messages.SceneUpdate(entities=entities)
