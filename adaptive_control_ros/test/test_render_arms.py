"""render.sh's renderer and live_view's scene on the URDF arms: the meshes are drawn and move
with the joints (the pixels of a frame change where the arm moved)."""
import numpy as np
import pytest

from adaptive_control_ros.watching import render
from adaptive_control_ros.watching.live_scene import RobotScene
from msgs_schema.mujoco_model import mujoco_model

START = {"ur5": [0.0, -1.2, 1.4, -1.8, -1.57, 0.0],
         "panda": [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]}


def _recording(arm):
    m = mujoco_model(arm)
    names = tuple(m.joint(i).name for i in range(m.njnt))
    t = np.linspace(0.0, 2.0, 21)
    q = np.array(START[arm]) + np.outer(np.sin(t), np.full(len(names), 0.6))
    return render.Recording(arm, names, t, q, np.zeros(0), np.zeros((0, 0)))


@pytest.mark.parametrize("arm", ["ur5", "panda"])
def test_video_frames_show_the_arm_moving(arm):
    try:
        renderer = render.RunRenderer(_recording(arm), 160, 120, paths=False)
    except render.RenderError as err:
        pytest.skip(f"no offscreen OpenGL here: {err}")
    rec = renderer.recording
    first, later = renderer.frame(rec.position[0], 0.0), renderer.frame(rec.position[15], 1.5)
    # the empty scene (every geom hidden) is the background the arm is drawn on
    renderer.renderer.scene.flags[mujoco_flag()] = 0
    renderer.model.geom_rgba[:, 3] = 0.0
    renderer.model.mat_rgba[:, 3] = 0.0
    empty = renderer.frame(rec.position[0], 0.0)
    covered = np.any(first != empty, axis=2).mean()
    moved = np.any(np.abs(first.astype(int) - later.astype(int)) > 30, axis=2).mean()
    print(f"{arm}: arm covers {covered:.1%} of the frame, {moved:.1%} of the pixels change")
    assert covered > 0.03 and moved > 0.01


def mujoco_flag():
    import mujoco
    return mujoco.mjtRndFlag.mjRND_SKYBOX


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
