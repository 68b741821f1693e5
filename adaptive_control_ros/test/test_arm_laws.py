"""Every law on the UR5 and the Franka Panda (issue 24): the shipped gains configs
(config/ur5_*.yaml, config/panda_*.yaml: each law, the composite law with each estimator) pass
the sampled-data check unclamped and track the Fourier excitation path in process, started at
rest at the path's start (plant_sim_ros/config/ur5.yaml, panda.yaml), over its first
``DURATION`` s.

Measured over those 3 s: the largest |q_i - q_d,i| from 1.3e-4 rad (computed torque with the
URDF's values) to 1.5e-2 (indirect) on the UR5, 2.2e-4 to 3.7e-2 (indirect) on the Panda; the
RMS of the last 20 % from 6.9e-5 (computed torque) to 1.3e-3 (self-tuning) on the UR5, 9.1e-5
to 3.0e-3 (robust) on the Panda. The adaptive laws start 30 % low
(a0_model_scale 0.7): computed torque with that model ends 11-58 times worse than each of them.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from adaptive_control_ros.build import LAWS, build_law, build_plant, build_reference, ros_parameters
from adaptive_control_ros.estimation.estimators import ESTIMATORS
from adaptive_control_ros.runner import run_closed_loop

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "adaptive_control_ros" / "config"
ARMS = {"ur5": 36, "panda": 50}
"""Arm -> its number of base parameters (the Panda's 7 viscous columns among them)."""
DURATION = 3.0
LARGEST_ERROR = 0.05
"""rad: |q_i - q_d,i| stays below this over the run (every joint, every law)."""
LATE_RMS = 5e-3
"""rad: RMS of q - q_d over the last 20 % of the run."""
ADAPTIVE = ("direct", "indirect", "composite", "composite_gradient", "composite_sls",
            "composite_efls")


def config_names() -> list[str]:
    """The configs every arm ships: each law of LAWS, the composite law once per estimator
    (``composite`` is BGF's, the default)."""
    names = [law for law in LAWS if law != "composite"]
    return sorted(names + ["composite"] + [f"composite_{e}" for e in ESTIMATORS if e != "bgf"])


CASES = [(arm, name) for arm in ARMS for name in config_names()]


def run(arm: str, values: dict, duration: float = DURATION):
    """The runner's log of ``values`` (controller parameters) on ``arm`` along its Fourier
    path, the plant and the path from the arm's shipped files, and the law."""
    plant = build_plant(ros_parameters(ROOT / "plant_sim_ros" / "config" / f"{arm}.yaml", "plant"))
    reference = build_reference(ros_parameters(
        ROOT / "trajectory_ros" / "config" / f"{arm}_fourier.yaml", "trajectory"))
    law = build_law(values)
    return run_closed_loop(plant, law, reference, duration), law


@lru_cache(maxsize=None)
def run_config(arm: str, name: str):
    """``run`` of the shipped ``{arm}_{name}.yaml`` (once per module)."""
    return run(arm, ros_parameters(CONFIG / f"{arm}_{name}.yaml", "controller"))


def late_rms(error: np.ndarray) -> float:
    late = error[int(0.8 * len(error)):]
    return float(np.sqrt(np.mean(late ** 2)))


def test_every_law_and_estimator_has_a_config_on_each_arm():
    shipped = {p.stem for p in CONFIG.glob("*.yaml")}
    expected = {f"{arm}_{name}" for arm, name in CASES}
    assert expected <= shipped, sorted(expected - shipped)
    for arm, name in CASES:
        values = ros_parameters(CONFIG / f"{arm}_{name}.yaml", "controller")
        assert values["model"] == arm
        law, _, estimator = name.partition("_") if name.startswith("composite") else (name, "", "")
        assert values["controller"] == law
        if law == "composite":
            assert values["estimator"] == (estimator or "bgf")


def test_the_plant_starts_where_the_path_starts():
    for arm in ARMS:
        plant = build_plant(ros_parameters(ROOT / "plant_sim_ros" / "config" / f"{arm}.yaml",
                                           "plant"))
        reference = build_reference(ros_parameters(
            ROOT / "trajectory_ros" / "config" / f"{arm}_fourier.yaml", "trajectory"))
        q_d, dq_d, _ = reference(0.0)
        np.testing.assert_allclose(plant.position, q_d, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(plant.velocity, 0.0)
        assert np.abs(dq_d).max() < 1e-12


@pytest.mark.parametrize("arm,name", CASES)
def test_law_tracks_the_fourier_path(arm, name):
    """Gains accepted unclamped (``build_law`` raises on refused ones), the run finite, the
    error bounded and small at the end; the numbers printed."""
    log, law = run_config(arm, name)
    assert log.warning is None, log.warning
    error = log.position_error
    assert np.all(np.isfinite(error)) and np.all(np.isfinite(log.effort))
    largest, late, final = np.abs(error).max(), late_rms(error), np.abs(error[-1]).max()
    print(f"{arm} {name}: RMS {np.sqrt(np.mean(error ** 2)):.2e} rad, last 20 % {late:.2e}, "
          f"largest {largest:.2e}, final |e| {final:.2e}")
    assert largest < LARGEST_ERROR, (arm, name, largest)
    assert late < LATE_RMS, (arm, name, late)
    if name in ADAPTIVE or name == "computed_torque":
        assert len(law.parameter_names) == ARMS[arm]


@pytest.mark.parametrize("arm", ARMS)
def test_adaptation_undoes_the_30_percent_error(arm):
    """Computed torque with the adaptive laws' start (a0_model_scale 0.7) against each adaptive
    law from it: every one ends with a smaller late RMS error, and has moved its estimate."""
    values = ros_parameters(CONFIG / f"{arm}_computed_torque.yaml", "controller")
    fixed = late_rms(run(arm, {**values, "a0_model_scale": 0.7})[0].position_error)
    print(f"{arm} computed torque 30 % low: last 20 % RMS {fixed:.2e} rad")
    for name in ("direct", "indirect", "composite"):
        log, _ = run_config(arm, name)
        adapted = late_rms(log.position_error)
        print(f"  {name}: {adapted:.2e} rad ({fixed / adapted:.0f} x smaller)")
        assert adapted < 0.5 * fixed, (name, adapted, fixed)
        assert np.abs(log.parameter_estimate[-1] - log.parameter_estimate[0]).max() > 1e-3


def test_parameter_summary_numbers_and_shortens_the_base_parameters():
    """The start-up line: the count, the source, each parameter numbered (a0's order) by its
    first term and how many more the combination holds."""
    from adaptive_control_ros.nodes.controller_node import parameter_summary

    law = build_law(ros_parameters(CONFIG / "ur5_computed_torque.yaml", "controller"))
    names = law.parameter_names
    text = parameter_summary(names, law.regressor.structure.reference)
    print(text)
    assert text.startswith("36 parameters a (base parameters of ur5_robot.urdf): ")
    items = text.split(": ", 1)[1].split(", ")
    assert len(items) == 36
    first_terms = names[0].count(" + ") + names[0].count(" - ")
    assert first_terms > 0 and items[0] == f"1 {names[0].split(' ')[0]} +{first_terms}"
    single = [i for i, n in enumerate(names) if " " not in n]
    assert single and all(items[i] == f"{i + 1} {names[i]}" for i in single)
    assert len(text) < sum(len(n) for n in names)
