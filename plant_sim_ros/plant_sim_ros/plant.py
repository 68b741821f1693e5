"""MuJoCo plant: a robot model advanced one control period per effort command.

The plant holds the effort over the control period (zero-order hold, as a digital controller
does) and integrates ``physics_dt`` steps of MuJoCo inside it. Options that the seeds' experiments
need are generic model edits:
- ``joint_damping``: viscous damping per joint, unknown to the controller (report: b = 100 on
  the TR-robot's phi); MuJoCo's integrators treat joint damping implicitly.
- ``joint_friction``: dry (Coulomb) friction per joint, the largest friction force or torque
  (MuJoCo's ``frictionloss``: a soft constraint of the solver, so a joint held below it creeps
  slowly instead of sticking exactly), unknown to the controller.
- ``mass_schedule``: a body whose mass follows ``m(t) = mean + amplitude sin(omega t)`` (report:
  payload m2(t) = 2 + sin(0.5 t)). The mass is set before each control period; MuJoCo then
  simulates ``M(q, t) q'' + C(q, q', t) q' = tau`` with the current mass and leaves out the
  ``dM/dt q'`` term a changing mass would add (no thrust from the mass that comes and goes).
- ``spring_stiffness``: stiffness of the model's tendon springs (the flexible XY-table's shaft).
- ``payload``: a payload picked up by the tool at a sim time and dropped at another
  (``payload`` module: a massless body welded to ``payload_frame`` that takes the payload's
  mass, centre of mass and inertia between the two), unknown to the controller.
- measurement noise (Gaussian, per joint standard deviation) and encoder quantisation on the
  published positions, off by default; an external disturbance effort added to the applied one.

No rclpy here: the node in ``plant_node`` maps topics and parameters onto this class.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Sequence

import mujoco
import numpy as np

from msgs_schema.values import per_joint

from msgs_schema.mujoco_model import compile_spec, mujoco_spec
from msgs_schema.robot_descriptions import NO_EFFORT_LIMIT, RobotDescription, describe

from .payload import BODY as PAYLOAD_BODY, Payload, add_payload_body, set_payload


STRUCTURE = ("model", "contacts", "mode", "control_period", "physics_dt", "seed", "stop_after",
             "stop_action", "wait_for_subscribers", "mass_schedule_body", "mass_schedule",
             "viewer", "payload_frame")
RUNTIME = ("initial_position", "initial_velocity", "effort_limit", "command_timeout",
           "timeout_action", "resend_period", "joint_damping", "joint_friction", "disturbance",
           "position_noise_std", "encoder_resolution", "pause_at", "publish_velocity",
           "spring_stiffness", "payload_mass", "payload_com", "payload_inertia",
           "payload_attach_time", "payload_drop_time")
PAYLOAD_PARAMETERS = {"payload_mass": "mass", "payload_com": "com", "payload_inertia": "inertia",
                      "payload_attach_time": "attach_time", "payload_drop_time": "drop_time"}
"""plant_node's parameters: fixed for the node's life, and settable while it runs."""


@dataclass(frozen=True)
class MassSchedule:
    """``m(t) = mean + amplitude sin(omega t)`` for one body."""

    body: str
    mean: float
    amplitude: float
    omega: float

    def mass(self, t: float) -> float:
        return self.mean + self.amplitude * np.sin(self.omega * t)


_DIVERGENCE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                        mujoco.mjtWarning.mjWARN_BADQACC)
_BADQPOS, _BADQVEL, _BADQACC = (int(w) for w in _DIVERGENCE_WARNINGS)
assert (_BADQVEL, _BADQACC) == (_BADQPOS + 1, _BADQPOS + 2)  # one slice of the counters
_FLOAT = np.dtype(np.float64)


class SimulationDiverged(RuntimeError):
    """MuJoCo's integration diverged within a step (a position, velocity or acceleration NaN
    or beyond ``mjMAXVAL``). MuJoCo then resets the data to qpos0 and t = 0 and steps on; the
    plant instead restores the state before the step, so that time stays monotonic."""


def _hold_effort_kernel():
    """``step_kernels.hold_effort``, compiled or loaded from numba's on-disk cache now (numba is
    imported here: a plant built only to be read, ``stepped=False``, never loads it)."""
    from . import step_kernels
    step_kernels.warm_up()
    return step_kernels.hold_effort


def _never_stepped(*_) -> int:
    raise RuntimeError("this MujocoPlant was built with stepped=False: it is read, never stepped")


def payload_of(values: Mapping[str, Any], base: Payload = Payload()) -> Payload:
    """The Payload of plant_node's ``payload_*`` parameter ``values`` (missing: ``base``'s);
    ValueError with the reason for a payload that cannot be."""
    given = {}
    for name, field_name in PAYLOAD_PARAMETERS.items():
        if name in values:
            v = values[name]
            given[field_name] = tuple(float(x) for x in v) if isinstance(v, (list, tuple)) else float(v)
    return Payload(**{**vars(base), **given})


def payload_error(values: Mapping[str, Any]) -> Optional[str]:
    """Why the ``payload_*`` parameter ``values`` make no payload, or None (plant_node's check
    of every set: the old values are kept when refused)."""
    try:
        payload_of(values)
    except ValueError as err:
        return str(err)
    return None


class MujocoPlant:
    """One robot, stepped by control periods with a held effort (``stepped=False``: one only
    read, e.g. for its model's defaults, never stepped: it skips loading the compiled step)."""

    def __init__(
        self,
        model: str | Path,
        control_period: float = 1e-3,
        physics_dt: float = 1e-3,
        initial_position: Optional[Sequence[float]] = None,
        initial_velocity: Optional[Sequence[float]] = None,
        effort_limit: Optional[Sequence[float]] = None,
        joint_damping: Optional[Sequence[float]] = None,
        mass_schedule: Optional[MassSchedule] = None,
        spring_stiffness: Optional[float] = None,
        position_noise_std: Optional[Sequence[float]] = None,
        encoder_resolution: Optional[Sequence[float]] = None,
        disturbance: Optional[Sequence[float]] = None,
        seed: int = 0,
        stepped: bool = True,
        contacts: bool = False,
        payload_frame: str = "",
    ):
        self.description = model if isinstance(model, RobotDescription) else describe(model)
        self.path = self.description.path
        spec = mujoco_spec(self.description, contacts=contacts)
        frame = payload_frame or self.description.tool_frame or spec.bodies[-1].name
        add_payload_body(spec, frame)
        self.payload_frame = frame
        self.model = compile_spec(spec, self.description)
        self.data = mujoco.MjData(self.model)
        m = self.model
        n_sub = control_period / physics_dt
        if physics_dt <= 0 or control_period <= 0 or abs(n_sub - round(n_sub)) > 1e-9:
            raise ValueError(
                f"control_period {control_period} must be a positive multiple of physics_dt {physics_dt}"
            )
        self.substeps = int(round(n_sub))
        self.control_period = control_period
        m.opt.timestep = physics_dt
        if m.nq != m.nv or np.any(m.jnt_type == mujoco.mjtJoint.mjJNT_FREE) or np.any(
            m.jnt_type == mujoco.mjtJoint.mjJNT_BALL
        ):
            raise ValueError("the plant takes fixed-base robots of hinge and slide joints only")
        self.n = m.nv
        self.joint_names = [m.joint(i).name for i in range(m.njnt)]
        # Actuated joints, in actuator order (the order of the effort command).
        if np.any(m.actuator_trntype != mujoco.mjtTrn.mjTRN_JOINT):
            raise ValueError("every actuator must drive a joint")
        self.actuated = np.array([m.jnt_dofadr[j] for j in m.actuator_trnid[:, 0]], dtype=int)
        self.actuated_names = [self.joint_names[m.dof_jntid[i]] for i in self.actuated]
        self.n_actuators = m.nu
        self._gear = m.actuator_gear[:, 0].copy()
        self._effort_bounds = np.zeros((2, m.nu))  # the clip's lower and upper rows
        self.disturbance = np.zeros(self.n)  # set in place: the step's arrays are bound once

        self.set_effort_limit(effort_limit)
        if joint_damping is not None:
            self.set_joint_damping(joint_damping)
        if spring_stiffness is not None:
            self.set_spring_stiffness(spring_stiffness)
        self.mass_schedule = mass_schedule
        if mass_schedule is not None:
            self._mass_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, mass_schedule.body)
            if self._mass_body < 0:
                raise ValueError(f"model has no body {mass_schedule.body!r}")
            if mass_schedule.mean - abs(mass_schedule.amplitude) <= 0:
                raise ValueError("a scheduled mass must stay positive")
        self._payload_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, PAYLOAD_BODY)
        self.payload = Payload()
        self._payload_on = False
        self._payload_steps: list[int] = []  # the steps at which the payload comes or goes
        self.set_measurement(position_noise_std, encoder_resolution)
        self.set_disturbance(disturbance)
        self.set_initial_state(initial_position, initial_velocity)
        self._rng = np.random.default_rng(seed)
        self._seed = seed
        self.effort = np.zeros(self.n_actuators)  # held over the last period, per actuator
        self.applied_effort = np.zeros(self.n)
        self.clip_count = 0
        self.steps = 0
        self._saved = np.zeros(m.nq + m.nv + m.na)  # (qpos, qvel, act) of before the step
        # a live view of MuJoCo's counters of the divergence warnings (consecutive in mjtWarning)
        self._divergences = self.data.warning.number[_BADQPOS:_BADQACC + 1]
        d = self.data  # MjData's arrays, viewed once (the views stay valid with the data)
        self._hold_arrays = (self._effort_bounds, self.effort, self._gear, self.actuated,
                             self.applied_effort, d.ctrl, d.qpos, d.qvel, d.act, self._saved)
        self._model_data = (m, d)
        self._hold_effort = _hold_effort_kernel() if stepped else _never_stepped
        self.reset()

    def _per_joint(self, values, default, name) -> np.ndarray:
        return per_joint(name, values, self.n, default=default)

    def _per_actuator(self, values, default, name) -> np.ndarray:
        return per_joint(name, values, self.model.nu, default=default, allow_inf=True)

    # -- state -------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Sim time: control periods stepped times the period (exact, no float drift)."""
        return self.steps * self.control_period

    @property
    def position(self) -> np.ndarray:
        return self.data.qpos

    @property
    def velocity(self) -> np.ndarray:
        return self.data.qvel

    def measured_position(self) -> np.ndarray:
        """Positions as the encoders give them: noise, then quantisation, where switched on."""
        q = self.data.qpos.copy()
        if self._noisy:
            q += self.noise_std * self._rng.standard_normal(self.n)
        if self._quantised is not None:
            mask, step = self._quantised, self.resolution[self._quantised]
            q[mask] = np.round(q[mask] / step) * step
        return q

    def set_initial_state(self, position=None, velocity=None) -> None:
        """Initial state used by the next ``reset``."""
        self._q0 = self._per_joint(position, 0.0, "initial_position")
        self._dq0 = self._per_joint(velocity, 0.0, "initial_velocity")

    def set_joint_damping(self, damping) -> None:
        """Viscous damping per joint (N m s/rad or N s/m), from the next step on."""
        self.model.dof_damping[:] = self._per_joint(damping, 0.0, "joint_damping")

    def set_joint_friction(self, friction) -> None:
        """Dry friction per joint (N m or N, MuJoCo's frictionloss), from the next step on."""
        friction = self._per_joint(friction, 0.0, "joint_friction")
        if np.any(friction < 0):
            raise ValueError(f"joint_friction must be >= 0, got {friction.tolist()}")
        self.model.dof_frictionloss[:] = friction

    def set_spring_stiffness(self, stiffness: float) -> None:
        """Stiffness of every tendon spring of the model, from the next step on."""
        if self.model.ntendon == 0:
            raise ValueError(f"model {self.path.name} has no tendon spring to set")
        if not np.isfinite(stiffness) or stiffness < 0:
            raise ValueError(f"spring stiffness must be finite and >= 0, got {stiffness}")
        self.model.tendon_stiffness[:] = stiffness

    def set_payload(self, payload: Payload) -> None:
        """The payload and its pick-up and drop times; on or off the tool at once as the
        current sim time says, then at the first step that starts at or past each time."""
        self.payload = payload
        steps = (int(np.ceil(t / self.control_period - 1e-9)) for t in payload.event_times())
        self._payload_steps = sorted(k for k in steps if k > self.steps)
        self._put_payload()

    @property
    def payload_attached(self) -> bool:
        """Whether the payload is on the tool now (a 0 kg payload too)."""
        return self._payload_on

    def _payload_event(self) -> None:
        self._payload_steps.pop(0)
        self._put_payload()

    def _put_payload(self) -> None:
        self._payload_on = self.payload.attached_at(self.time)
        set_payload(self.model, self._payload_body, self.payload, self._payload_on)

    def set_effort_limit(self, limit) -> None:
        limit = self._per_actuator(limit, np.inf, "effort_limit")
        if np.any(limit <= 0):
            raise ValueError("effort_limit must be positive")
        self.effort_limit = limit
        self._effort_bounds[:] = -limit, limit

    def set_measurement(self, noise_std=None, resolution=None) -> None:
        """Position noise standard deviation and encoder resolution per joint (0: off)."""
        noise = self._per_joint(noise_std, 0.0, "position_noise_std")
        res = self._per_joint(resolution, 0.0, "encoder_resolution")
        if np.any(noise < 0) or np.any(res < 0):
            raise ValueError("noise and resolution must be >= 0")
        self.noise_std, self.resolution = noise, res
        # what measured_position applies, decided here rather than at every sample
        self._noisy = bool(np.any(noise > 0))
        self._quantised = res > 0 if np.any(res > 0) else None

    def set_disturbance(self, disturbance) -> None:
        """External effort per joint added to the actuators' (N m or N): MuJoCo's
        ``qfrc_applied``, from the next step on."""
        self.disturbance[:] = self._per_joint(disturbance, 0.0, "disturbance")
        self.data.qfrc_applied[:] = self.disturbance  # MuJoCo keeps it over every step

    # -- from node parameters ----------------------------------------------------------------
    @classmethod
    def from_structure(cls, values: Mapping[str, Any]) -> "MujocoPlant":
        """The plant of plant_node's structure parameters (``STRUCTURE``; missing: the node's
        defaults), before any run-time parameter is applied."""
        schedule = None
        if values.get("mass_schedule_body"):
            mean, amplitude, omega = (float(v) for v in values.get("mass_schedule", [2.0, 1.0, 0.5]))
            schedule = MassSchedule(values["mass_schedule_body"], mean, amplitude, omega)
        return cls(values.get("model", "tr_robot"),
                   control_period=float(values.get("control_period", 0.001)),
                   physics_dt=float(values.get("physics_dt", 0.001)),
                   mass_schedule=schedule, seed=int(values.get("seed", 0)),
                   contacts=bool(values.get("contacts", False)),
                   payload_frame=str(values.get("payload_frame", "")))

    def default_effort_limit(self) -> np.ndarray:
        """plant_node's default ``effort_limit``: the actuators' ctrlrange, ``NO_EFFORT_LIMIT``
        where none."""
        m = self.model
        return np.where(m.actuator_ctrllimited.astype(bool),
                        np.abs(m.actuator_ctrlrange).max(axis=1), NO_EFFORT_LIMIT)

    def apply_parameters(self, values: Mapping[str, Any], changed: Iterable[str]) -> None:
        """plant_node's run-time parameters ``changed`` (names) from ``values``, from the next
        step on (the initial state from the next ``reset``)."""
        changed = set(changed)
        if changed & {"initial_position", "initial_velocity"}:
            self.set_initial_state(values.get("initial_position"), values.get("initial_velocity"))
        if "effort_limit" in changed:
            self.set_effort_limit(values.get("effort_limit"))
        if "joint_damping" in changed:
            self.set_joint_damping(values.get("joint_damping"))
        if "joint_friction" in changed:
            self.set_joint_friction(values.get("joint_friction"))
        if "disturbance" in changed:
            self.set_disturbance(values.get("disturbance"))
        if changed & {"position_noise_std", "encoder_resolution"}:
            self.set_measurement(values.get("position_noise_std"), values.get("encoder_resolution"))
        if "spring_stiffness" in changed and "spring_stiffness" in values:
            self.set_spring_stiffness(float(values["spring_stiffness"]))
        if changed & set(PAYLOAD_PARAMETERS):
            self.set_payload(payload_of(values, self.payload))

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any]) -> "MujocoPlant":
        """The lockstep plant plant_node builds from its parameter ``values`` (a params file's
        ``ros__parameters``), in its sequence: the structure, every run-time parameter applied
        (missing: the node's defaults), then reset. Unknown names raise ValueError."""
        unknown = sorted(set(values) - set(STRUCTURE) - set(RUNTIME) - {"use_sim_time"})
        if unknown:
            raise ValueError(f"plant_node has no parameter {', '.join(unknown)}")
        if values.get("mode", "lockstep") != "lockstep":
            raise ValueError("the in-process plant is the lockstep plant (mode: lockstep)")
        if not values.get("publish_velocity", True):
            raise ValueError("publish_velocity false (positions only) needs the observer; "
                             "the in-process runner takes the plant's velocity")
        plant = cls.from_structure(values)
        full = {"effort_limit": plant.default_effort_limit().tolist(),
                "joint_damping": plant.model.dof_damping.tolist(),
                "joint_friction": plant.model.dof_frictionloss.tolist(), **values}
        plant.apply_parameters(full, RUNTIME)
        plant.reset()
        return plant

    def reset(self) -> None:
        """Back to the initial state at t = 0, with the noise generator re-seeded."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self._q0
        self.data.qvel[:] = self._dq0
        self._rng = np.random.default_rng(self._seed)
        self.steps = 0
        self.clip_count = 0
        self.effort[:] = 0.0
        self.applied_effort[:] = 0.0
        self._apply_schedule()
        self.set_payload(self.payload)  # its events again from t = 0
        mujoco.mj_forward(self.model, self.data)
        self.data.qfrc_applied[:] = self.disturbance  # for the steps (mj_resetData zeroed it)

    def _apply_schedule(self) -> None:
        if self.mass_schedule is not None:
            self.model.body_mass[self._mass_body] = self.mass_schedule.mass(self.time)

    # -- stepping ----------------------------------------------------------------------------
    def step(self, effort: Sequence[float]) -> None:
        """Hold ``effort`` (one value per actuator, clipped to the limits) for one period.

        Raises SimulationDiverged, with the state of before the step restored, when MuJoCo's
        integration diverges."""
        if type(effort) is not np.ndarray or effort.dtype is not _FLOAT or effort.ndim != 1:
            effort = self._effort_array(effort)
        clipped = self._hold_effort(effort, *self._hold_arrays)
        if clipped < 0:
            raise ValueError(f"effort must be {self.n_actuators} finite values, got {effort}")
        if clipped:
            self.clip_count += 1
        m, d = self._model_data
        warned, time_before = self._divergences.tolist(), d.time
        mujoco.mj_step(m, d, self.substeps)
        if self._divergences.tolist() != warned:
            self._restore(warned, time_before)
        self.steps += 1
        if self.mass_schedule is not None:
            self._apply_schedule()
        if self._payload_steps and self._payload_steps[0] == self.steps:
            self._payload_event()

    def _effort_array(self, effort) -> np.ndarray:
        """``effort`` as the 1-D float array ``step`` takes; ValueError if it is none."""
        try:
            array = np.array(effort, dtype=float)
        except (TypeError, ValueError):
            array = None
        if array is None or array.ndim != 1:
            raise ValueError(f"effort must be {self.n_actuators} finite values, got {effort}")
        return array

    def _restore(self, warned: list[int], time_before: float) -> None:
        """Put the state of before the step back (MuJoCo reset the data to qpos0 and t = 0)
        and raise SimulationDiverged naming the warnings the step raised."""
        d, nq, nv = self.data, self.model.nq, self.model.nv
        kinds = [wt.name for wt, before, after in
                 zip(_DIVERGENCE_WARNINGS, warned, self._divergences.tolist()) if after != before]
        saved = self._saved
        d.qpos[:], d.qvel[:], d.act[:] = saved[:nq], saved[nq:nq + nv], saved[nq + nv:]
        d.time = time_before
        mujoco.mj_forward(self.model, d)
        d.qfrc_applied[:] = self.disturbance
        raise SimulationDiverged(
            f"MuJoCo diverged ({', '.join(kinds)}) in the step from t = {time_before:.6f} s"
            f" with effort {self.effort.tolist()}; state of t = {time_before:.6f} s restored")

    def energy(self) -> tuple[float, float]:
        """(kinetic, potential) energy of the current state, springs and gravity included."""
        m, d = self.model, self.data
        enabled = m.opt.enableflags
        m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
        mujoco.mj_forward(m, d)
        mujoco.mj_energyPos(m, d)
        mujoco.mj_energyVel(m, d)
        m.opt.enableflags = enabled
        return float(d.energy[1]), float(d.energy[0])

    def mass_matrix(self) -> np.ndarray:
        """M(q) at the current state (dense)."""
        M = np.zeros((self.n, self.n))
        mujoco.mj_fullM(self.model, self.data, M)
        return M
