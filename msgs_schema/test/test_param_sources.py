"""param_sources: where each override of a node comes from, read from its ROS arguments."""
from msgs_schema.param_sources import Source, missing_params_file, ros_arguments, sources

FILE = """
/**:
  ros__parameters:
    model: tr_robot
    kdd: 5.0
controller:
  ros__parameters:
    lamda: [1.0]
    gains:
      k1: 2.0
/plant:
  ros__parameters:
    joint_damping: [1.0, 2.0]
/**/controller:
  ros__parameters:
    shared_wild: 1
ns:
  controller:
    ros__parameters:
      in_ns: 1
"""


def test_ros_arguments_are_those_after_ros_args_until_the_end_token():
    assert ros_arguments(["prog", "x", "--ros-args", "-p", "a:=1", "--", "y",
                          "--ros-args", "-r", "b:=c"]) == ["-p", "a:=1", "-r", "b:=c"]
    assert ros_arguments(["prog", "-p", "a:=1"]) == []


def test_own_and_shared_sections_of_a_params_file(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(FILE)
    got = sources(["prog", "--ros-args", "--params-file", str(path)], "/controller")
    assert {name: s.own for name, s in got.items()} == {
        "model": False, "kdd": False, "lamda": True, "gains.k1": True, "shared_wild": False}
    assert got["lamda"].where == f"{path}, section controller"
    assert got["kdd"].where == f"{path}, section /**"
    # the plant's own section reaches the plant only; the namespaced one a node in /ns only
    plant = sources(["--ros-args", "--params-file", str(path)], "/plant")
    assert plant["joint_damping"].own and "lamda" not in plant and not plant["kdd"].own
    ns = sources(["--ros-args", "--params-file", str(path)], "/ns/controller")
    assert ns["in_ns"].own and "lamda" not in ns and ns["shared_wild"] == Source(
        f"{path}, section /**/controller", False)


def test_p_overrides_are_own_and_win_over_a_shared_section(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(FILE)
    got = sources(["--ros-args", "--params-file", str(path), "-p", "kdd:=1.0",
                   "--param", "controller:x:=2", "-p", "plant:y:=3"], "/controller")
    assert got["kdd"] == Source("-p kdd:=1.0", True)
    assert got["x"] == Source("--param controller:x:=2", True)
    assert "y" not in got  # meant for another node


def test_missing_params_file_is_named(tmp_path):
    present = tmp_path / "p.yaml"
    present.write_text(FILE)
    args = ["--ros-args", "--params-file", str(present), "--params-file", str(tmp_path / "no.yaml")]
    assert missing_params_file(args) == str(tmp_path / "no.yaml")
    assert missing_params_file(args[:3]) is None
