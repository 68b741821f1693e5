"""render.sh's renderer and live_view's scene on the URDF arms: the meshes are drawn and move
with the joints (the pixels of a frame change where the arm moved)."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from adaptive_control_ros.watching.live_scene import RobotScene

START = {"ur5": [0.0, -1.2, 1.4, -1.8, -1.57, 0.0],
         "panda": [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]}


FRAMES = """
import json, sys
import numpy as np
from adaptive_control_ros.watching import render
from msgs_schema.mujoco_model import mujoco_model
arm, start = sys.argv[1], json.loads(sys.argv[2])
m = mujoco_model(arm)
names = tuple(m.joint(i).name for i in range(m.njnt))
t = np.linspace(0.0, 2.0, 21)
q = np.array(start) + np.outer(np.sin(t), np.full(len(names), 0.6))
renderer = render.RunRenderer(render.Recording(arm, names, t, q, np.zeros(0), np.zeros((0, 0))),
                              160, 120, paths=False)
first, later = renderer.frame(q[0], 0.0), renderer.frame(q[15], 1.5)
arm_geoms = renderer.model.geom_bodyid > 0  # hidden: the floor the arm is drawn on
renderer.model.geom_matid[arm_geoms] = -1
renderer.model.geom_rgba[arm_geoms, 3] = 0.0
empty = renderer.frame(q[0], 0.0)
print(json.dumps({"covered": float(np.any(first != empty, axis=2).mean()),
                  "moved": float(np.any(np.abs(first.astype(int) - later.astype(int)) > 30,
                                        axis=2).mean())}))
"""


@pytest.mark.processes
@pytest.mark.parametrize("arm", ["ur5", "panda"])
def test_video_frames_show_the_arm_moving(arm):
    """Rendered in a process of its own with MUJOCO_GL=egl, as render.sh renders (MuJoCo picks
    its OpenGL back end once per process, at its first import)."""
    done = subprocess.run([sys.executable, "-c", FRAMES, arm, json.dumps(START[arm])],
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, "MUJOCO_GL": "egl"})
    if done.returncode != 0 and "no OpenGL context" in done.stderr:
        pytest.skip(f"no offscreen OpenGL here: {done.stderr.strip().splitlines()[-1]}")
    assert done.returncode == 0, done.stderr
    seen = json.loads(done.stdout.strip().splitlines()[-1])
    print(f"{arm}: the arm covers {seen['covered']:.1%} of the frame, {seen['moved']:.1%} of "
          "the pixels change")
    assert seen["covered"] > 0.03 and seen["moved"] > 0.01


@pytest.mark.parametrize("arm", ["ur5", "panda"])
def test_live_scene_draws_the_arm_links_and_follows_the_joints(arm):
    scene = RobotScene(arm)
    names = list(scene.qpos_address)
    scene.pose(names, START[arm])
    before = [p.position for p in scene.skeleton()[1]]
    scene.pose(names, np.array(START[arm]) + 0.5)
    after = [p.position for p in scene.skeleton()[1]]
    assert len(before) >= len(names)
    assert max(np.abs(np.subtract(a, b)).max() for a, b in zip(after, before)) > 0.05


def test_live_scene_sends_the_meshes_once_in_a_while_and_their_frames_every_update():
    from adaptive_control_ros.watching.live_scene import (PathTrail, frame_transforms,
                                                          scene_update)

    scene = RobotScene("ur5")
    names = list(scene.qpos_address)
    assert len(scene.mesh_geoms) == 7  # base, shoulder, upper arm, forearm, three wrists
    assert sum(len(scene.mesh_triangles(g)) for g in scene.mesh_geoms) == 5328
    scene.pose(names, START["ur5"])
    pose_only = len(scene_update(scene, 0, None).encode())
    with_meshes = len(scene_update(scene, 0, (PathTrail(), PathTrail())).encode())
    # the triangles (5,328 x 3 points) come with the paths only; a pose is a few kB
    assert with_meshes > 5328 * 3 * 20 > 50 * pose_only
    transforms = len(frame_transforms(scene, 0).encode())
    assert transforms < 1500  # 7 frames
    before = {frame: p for frame, p, _ in scene.mesh_poses()}
    scene.pose(names, np.array(START["ur5"]) + 0.4)
    after = {frame: p for frame, p, _ in scene.mesh_poses()}
    assert len(before) == 7 and all(f.startswith("mesh/") for f in before)
    assert max(np.abs(np.subtract(after[f], before[f])).max() for f in before) > 0.05
    # the triangles are in the geom's frame: they fill MuJoCo's bounding box of the geom there
    for g in scene.mesh_geoms:
        local = scene.mesh_triangles(g).reshape(-1, 3)
        centre, half = scene.model.geom_aabb[g][:3], scene.model.geom_aabb[g][3:]
        np.testing.assert_allclose(local.max(axis=0), centre + half, rtol=0, atol=1e-6)
        np.testing.assert_allclose(local.min(axis=0), centre - half, rtol=0, atol=1e-6)
