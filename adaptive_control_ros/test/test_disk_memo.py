"""disk_memo: a stored result is returned exactly, a changed key or code recomputes, a damaged
entry is recomputed and replaced; the smallest inertia it serves equals a fresh search."""
import numpy as np
import pytest

from adaptive_control_ros import disk_memo
from adaptive_control_ros.laws import sampled_data
from adaptive_control_ros.model.robot_model import RobotModel


@pytest.fixture
def memo_dir(tmp_path, monkeypatch):
    monkeypatch.setattr(disk_memo, "MEMO_DIR", tmp_path / "memo")
    return tmp_path / "memo"


def test_stored_result_returned_and_keys_kept_apart(memo_dir, tmp_path):
    source = tmp_path / "code.py"
    source.write_text("v = 1\n")
    calls = []

    def compute():
        calls.append(1)
        return {"x": np.array([0.1 + 0.2, np.pi]), "i": np.arange(3)}

    first = disk_memo.memo("demo", ("key", b"\x00\x01"), (source,), compute)
    again = disk_memo.memo("demo", ("key", b"\x00\x01"), (source,), compute)
    assert len(calls) == 1
    assert again["x"].tobytes() == first["x"].tobytes() and again["i"].tolist() == [0, 1, 2]
    disk_memo.memo("demo", ("other key", b"\x00\x01"), (source,), compute)
    assert len(calls) == 2
    source.write_text("v = 2\n")  # a new code version
    disk_memo.memo("demo", ("key", b"\x00\x01"), (source,), compute)
    assert len(calls) == 3
    assert len(list(memo_dir.glob("demo-*.npz"))) == 3 and not list(memo_dir.glob("*.tmp"))


def test_damaged_entry_recomputed(memo_dir, tmp_path):
    source = tmp_path / "code.py"
    source.write_text("")
    disk_memo.memo("demo", ("k",), (source,), lambda: {"x": np.ones(2)})
    (entry,) = memo_dir.glob("demo-*.npz")
    entry.write_bytes(b"not a zip")
    assert disk_memo.memo("demo", ("k",), (source,), lambda: {"x": np.zeros(2)})["x"].tolist() == [0, 0]
    assert disk_memo.memo("demo", ("k",), (source,), lambda: {"x": np.ones(2)})["x"].tolist() == [0, 0]


def test_smallest_inertia_from_memo_equals_fresh_search(memo_dir):
    robot = RobotModel("tr_robot")
    fresh = sampled_data._search(robot, 256, 0, (0.1, 0.1))
    sampled_data.smallest_inertia.cache_clear()
    stored = sampled_data.smallest_inertia(robot, scale=(0.1, 0.1))  # computes and stores
    sampled_data.smallest_inertia.cache_clear()
    served = sampled_data.smallest_inertia(robot, scale=(0.1, 0.1))  # from the file
    assert len(list(memo_dir.glob("smallest_inertia-*.npz"))) == 1
    assert served == stored == fresh
