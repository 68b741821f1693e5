"""A gain set accepted but clamped to the sampled-data limit (``limit_action: clamp``) says so
to the caller of an in-process run, not only in the node's log: ``build_law`` leaves the law's
warning in ``law.warning`` and ``run_closed_loop`` returns it in its log."""
from __future__ import annotations

from pathlib import Path

import pytest

from adaptive_control_ros.build import (GainsRefused, build_law, build_plant, build_reference,
                                        ros_parameters)
from adaptive_control_ros.runner import run_closed_loop

ROOT = Path(__file__).resolve().parents[2]


def run_pid(**gains):
    law = build_law({**ros_parameters(ROOT / "adaptive_control_ros/config/arm3_pid.yaml",
                                      "controller"), **gains})
    plant = build_plant(ros_parameters(ROOT / "plant_sim_ros/config/arm3.yaml", "plant"))
    reference = build_reference(ros_parameters(ROOT / "trajectory_ros/config/arm_setpoint.yaml",
                                               "trajectory"))
    return law, run_closed_loop(plant, law, reference, 0.02)


def test_a_clamped_gain_set_reaches_the_caller_of_an_in_process_run():
    law, log = run_pid(K=[5000.0, 297.0, 55.0], limit_action="clamp")
    # arm3 at T = 1 ms: K + gamma^-2 <= 0.9 x 2 lambda_min(M) / T = 1107 N m s/rad
    assert log.warning == law.warning
    assert log.warning.startswith(
        "K + gamma^-2 = 5004 N m s/rad exceeds the sampled-data limit 1107")
    assert "clamped: K <=" in log.warning
    assert log.gain[-1, 0] == pytest.approx(1103, abs=1)  # and the run used the clamped K


def test_gains_within_the_limit_give_no_warning_and_refused_ones_raise():
    _, log = run_pid()
    assert log.warning is None
    with pytest.raises(GainsRefused, match="exceeds the sampled-data limit 1107"):
        run_pid(K=[5000.0, 297.0, 55.0])  # limit_action: refuse
