"""plant_node: a MuJoCo plant (``plant.MujocoPlant``) on ROS 2 topics.

Publishes ``/clock`` and ``/joint_states`` (header stamp = sim time; name, position, velocity,
effort = the effort applied over the period that ended at the stamp) each control period and
takes ``/effort_controller/commands`` (one effort per actuated joint, JointGroupEffortController
style).

``mode: lockstep`` (default): after publishing the state of stamp t_k the plant waits for one
command, holds it over [t_k, t_k + T], publishes t_{k+1}. Until a command comes it re-announces
the same state every ``resend_period`` wall seconds, so nodes may start in any order. Sim time
is frozen while it waits, so a missing controller moves nothing.
``pause_at`` (lockstep): once sim time reaches it, the plant holds the state of that stamp
unpublished, reports ``paused`` on ``/plant/status`` and waits for ``~/resume``; whatever is
changed meanwhile (``scripts/param.sh set --at T``) acts from that stamp on, on any machine.
A payload (``payload_mass``, ``payload_com``, ``payload_inertia`` on ``payload_frame``) is picked
up at ``payload_attach_time`` and dropped at ``payload_drop_time`` (sim s; ``plant.payload``), or
now by ``~/attach_payload`` and ``~/drop_payload`` (std_srvs/Trigger), which set those
parameters to the current sim time, so the bag's parameter events say when it happened.
URDF robots: locked joints (Panda's fingers) are published at their fixed positions after the
simulated ones; ``contacts`` collides the URDF's collision geoms.
``mode: realtime``: a wall-clock timer steps every control period with the latest command held
(zero-order hold; the command subscription keeps only the newest, ``qos.LATEST``); with
``realtime_wait: spin`` the process polls its executor and the steady clock instead of the
timer (``msgs_schema.deadlines.DeadlineTicker``, ``runtime.run_nodes``). With no
command for ``command_timeout`` s the watchdog applies zero or the last effort
(``timeout_action``) and warns once per outage. With ``wait_for_subscribers`` the first tick
waits for the start gate as in lockstep (so that a recorder or controller started late misses
no tick).

A malformed command (wrong length, empty, a value NaN, Inf or beyond ``MAX_ABS_VALUE``) is
dropped and counted, the count logged at most once per ``DROP_REPORT_S``. A step on which
MuJoCo's integration diverges (``SimulationDiverged``) is redone with zero effort from the
state before it and counted; should that diverge too, the plant stops (its last state stays the
last good one). ``/plant/status`` reports the counters.
"""
from __future__ import annotations

import sys
import time

import numpy as np
from rclpy.clock import Clock as RosClock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from msgs_schema import qos, topics
from msgs_schema.deadlines import DeadlineTicker
from msgs_schema.layouts import PLANT_STATUS_LAYOUT, Encoder, SchemaError, decode_effort_command
from msgs_schema.parameters import ParameterSet, ParameterSpec
from msgs_schema.runtime import run_node
from msgs_schema.validation import DROP_REPORT_S, DropCounter

from msgs_schema.robot_descriptions import MODEL_HELP, model_error
from .plant import MujocoPlant, SimulationDiverged, payload_error
from .viewer import open_viewer

LOCKSTEP_POLL_S = 0.05
"""Lockstep: wall seconds between checks of the start gate, re-announcement and watchdog."""
START_SETTLE_S = 1.0
"""Lockstep start gate: wall seconds between the subscriber count being reached and state 0."""


def _structure_specs() -> list[ParameterSpec]:
    """Parameters fixed for the node's life (a change needs a restart: read-only)."""

    return [
        ParameterSpec("model", "string", "tr_robot", MODEL_HELP, read_only=True,
                      check=model_error),
        ParameterSpec("contacts", "bool", False, "URDF robots: collide the collision geoms "
                      "(off: the arm passes through itself and the floor, as the laws' model "
                      "assumes)", read_only=True),
        ParameterSpec("mode", "string", "lockstep", "lockstep (one period per command) or realtime",
                      read_only=True, choices=("lockstep", "realtime")),
        ParameterSpec("realtime_wait", "string", "timer", "realtime: how the plant waits for "
                      "its next tick: timer (an rclpy wall timer; the thread sleeps) or spin "
                      "(the process polls its executor and the steady clock: ticks closer to "
                      "their deadlines, for more CPU)",
                      read_only=True, choices=("timer", "spin")),
        ParameterSpec("control_period", "double", 0.001, "control period T (s)",
                      low=1e-5, high=1.0, read_only=True),
        ParameterSpec("physics_dt", "double", 0.001, "MuJoCo time step (s); divides control_period",
                      low=1e-6, high=1.0, read_only=True),
        ParameterSpec("seed", "integer", 0, "seed of the measurement-noise generator",
                      low=0, high=2**31 - 1, read_only=True),
        ParameterSpec("stop_after", "double", 0.0, "sim seconds after which the plant publishes "
                      "its last state and exits (0 = run until stopped)", low=0.0, high=1e9,
                      read_only=True),
        ParameterSpec("stop_action", "string", "exit", "at stop_after: exit (once the readers "
                      "have acknowledged), or idle (step no more, stay until SIGINT, so that a "
                      "lagging recorder still takes the last messages: a writer that leaves "
                      "takes its unread samples with it)", read_only=True,
                      choices=("exit", "idle")),
        ParameterSpec("wait_for_subscribers", "integer", 0, "publish the first state (realtime: "
                      "start ticking) only once /joint_states has this many subscriptions and "
                      "/effort_controller/commands a publisher (so a recorder misses nothing)",
                      low=0, high=100, read_only=True),
        ParameterSpec("wait_for_node", "string", "", "with wait_for_subscribers: also wait "
                      "until this node (its full name, e.g. /bag_recorder) has a /joint_states "
                      "subscription, so that other subscribers (a user's echo or hz tool) cannot "
                      "open the gate before it ('' for none)", read_only=True),
        ParameterSpec("mass_schedule_body", "string", "",
                      "body whose mass varies as mean + amplitude sin(omega t) ('' for none; "
                      "report: payload)", read_only=True),
        ParameterSpec("mass_schedule", "double_array", [2.0, 1.0, 0.5],
                      "[mean (kg), amplitude (kg), omega (rad/s)] of the mass schedule "
                      "(report: m2(t) = 2 + sin(0.5 t))", length=3, allow_empty=False,
                      read_only=True),
        ParameterSpec("payload_frame", "string", "", "body the payload attaches to ('': the "
                      "description's tool frame, UR5 tool0, Panda panda_hand_tcp, else the "
                      "model's last body)", read_only=True),
        ParameterSpec("viewer", "bool", False, "MuJoCo's passive viewer window (needs a "
                      "display; without one a warning and the plant runs on)", read_only=True),
    ]


def _runtime_specs(plant: MujocoPlant, lockstep: bool) -> list[ParameterSpec]:
    """Parameters that may change while the plant runs (applied from the next step)."""

    def pause_check(t: float):
        if t == 0.0:
            return None
        if not lockstep:
            return "pause_at applies to mode lockstep only"
        if t <= plant.time + 1e-12:
            return f"sim time is already {plant.time:.6f} s, not before {t} s"
        return None

    n, nu = plant.n, plant.n_actuators
    zeros = [0.0] * n
    limits = plant.default_effort_limit()
    specs = [
        ParameterSpec("initial_position", "double_array", zeros, f"q(0), {n} values; used at "
                      "start and by ~/reset", length=n),
        ParameterSpec("initial_velocity", "double_array", zeros, f"q'(0), {n} values", length=n),
        ParameterSpec("effort_limit", "double_array", limits.tolist(), "|effort| limit per "
                      "actuator (default: the model's ctrlrange, else 1e9 = none); larger "
                      "commands are clipped and counted", low=1e-12, high=1e12, length=nu),
        ParameterSpec("command_timeout", "double", 0.1, "watchdog: wall seconds without a command "
                      "before the safe effort is applied (realtime) or the late command is "
                      "logged as info (lockstep: the plant waits, no step is lost)", low=1e-4, high=3600.0),
        ParameterSpec("timeout_action", "string", "zero", "safe effort on timeout: zero or hold "
                      "(last effort)", choices=("zero", "hold")),
        ParameterSpec("resend_period", "double", 1.0, "lockstep: wall seconds between "
                      "re-announcements of the state while no command comes (each is counted "
                      "in /plant/status)", low=1e-3, high=60.0),
        ParameterSpec("joint_damping", "double_array", plant.model.dof_damping.tolist(),
                      "viscous damping per joint, unknown to the controller (report: b = 100 on "
                      "phi)", low=0.0, high=1e9, length=n),
        ParameterSpec("joint_friction", "double_array", plant.model.dof_frictionloss.tolist(),
                      "dry (Coulomb) friction per joint, the largest friction effort (MuJoCo "
                      "frictionloss), unknown to the controller", low=0.0, high=1e9, length=n),
        ParameterSpec("disturbance", "double_array", zeros, "external effort per joint",
                      low=-1e9, high=1e9, length=n),
        ParameterSpec("position_noise_std", "double_array", zeros, "standard deviation of the "
                      "position measurement noise per joint (0 = off)", low=0.0, high=1e3,
                      length=n),
        ParameterSpec("encoder_resolution", "double_array", zeros, "encoder quantum per joint "
                      "(0 = off)", low=0.0, high=1e3, length=n),
        ParameterSpec("pause_at", "double", 0.0, "lockstep: sim time (s) at which the plant "
                      "holds the state of the first stamp at or past it unpublished until "
                      "~/resume (0 = none)", low=0.0, high=1e9, check=pause_check),
        ParameterSpec("publish_velocity", "bool", True, "publish the simulator's exact joint "
                      "velocity (false: positions only, as an encoder-only drive)"),
        ParameterSpec("payload_mass", "double", 0.0, "mass of the payload the tool picks up "
                      "(kg), unknown to the controller", low=0.0, high=1e6),
        ParameterSpec("payload_com", "double_array", [0.0, 0.0, 0.0], "the payload's centre of "
                      "mass in the payload frame (m)", low=-1e3, high=1e3, length=3),
        ParameterSpec("payload_inertia", "double_array", [0.0], "the payload's inertia about "
                      "its centre of mass (kg m^2): 1 value (every axis), 3 (ixx, iyy, izz) or "
                      "6 (ixx, iyy, izz, ixy, ixz, iyz)", low=-1e6, high=1e6),
        ParameterSpec("payload_attach_time", "double", -1.0, "sim time (s) of the pick-up: the "
                      "payload is on the tool from the first step starting at or past it (0: "
                      "from the start, -1: never; ~/attach_payload sets it to now)",
                      low=-1.0, high=1e9),
        ParameterSpec("payload_drop_time", "double", -1.0, "sim time (s) of the drop (-1: "
                      "never; ~/drop_payload sets it to now)", low=-1.0, high=1e9),
    ]
    if plant.model.ntendon:
        specs.append(ParameterSpec("spring_stiffness", "double",
                                   float(plant.model.tendon_stiffness[0]),
                                   "stiffness k of the model's tendon spring (N m/rad)",
                                   low=0.0, high=1e9))
    return specs


class PlantNode(Node):
    """The plant on the ROS graph; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__("plant", **kwargs)
        self.structure = ParameterSet(self, _structure_specs())
        s = self.structure
        self.plant = MujocoPlant.from_structure(s.values)
        self.params = ParameterSet(self, _runtime_specs(self.plant, s["mode"] == "lockstep"),
                                   check_all=payload_error, on_change=self._apply)
        self._apply(dict(self.params.values))
        self.plant.reset()

        self.lockstep = s["mode"] == "lockstep"
        self.period_ns = int(round(s["control_period"] * 1e9))
        self.dropped = DropCounter(self.get_logger().warning, "commands")
        self.divergences = 0
        self.watchdog_timeouts = 0
        self.reannounced = 0
        self.watchdog_active = False
        self.paused = False
        self.stopped = False
        """stop_after reached: no more steps (finished too when stop_action is exit)."""
        self._last_command_wall = None
        self._last_publish_wall = time.monotonic()
        self._command = np.zeros(self.plant.n_actuators)

        self.clock_pub = self.create_publisher(Clock, topics.CLOCK, qos.CLOCK)
        self.state_pub = self.create_publisher(JointState, topics.JOINT_STATES, qos.LOOP)
        self.status_pub = self.create_publisher(Float64MultiArray, topics.PLANT_STATUS, qos.LOOP)
        self.status = Encoder(PLANT_STATUS_LAYOUT)
        self.create_subscription(Float64MultiArray, topics.EFFORT_COMMANDS, self._on_command,
                                 qos.LOOP if self.lockstep else qos.LATEST)
        self.create_service(Trigger, topics.PLANT_RESET, self._on_reset)
        self.create_service(Trigger, topics.PLANT_RESUME, self._on_resume)
        self.create_service(Trigger, topics.PLANT_ATTACH_PAYLOAD, self._on_attach_payload)
        self.create_service(Trigger, topics.PLANT_DROP_PAYLOAD, self._on_drop_payload)
        self._clock_msg = Clock()
        self._state_msg = JointState()
        # locked joints (Panda's fingers) are published at their fixed positions, as a driver
        # publishes a joint it does not move
        locked = self.plant.description.locked
        self._state_msg.name = list(self.plant.joint_names) + list(locked)
        self._locked_position = [float(v) for v in locked.values()]
        self._locked_zero = [0.0] * len(locked)
        if self.lockstep:
            self.create_timer(LOCKSTEP_POLL_S, self._on_resend_timer)
        elif s["realtime_wait"] == "spin":  # polled by runtime.run_nodes
            self.deadline_tickers = (DeadlineTicker(s["control_period"], self._on_realtime_tick),)
        else:
            self.create_timer(s["control_period"], self._on_realtime_tick)
        self.create_timer(1.0, self._publish_status)
        self.create_timer(DROP_REPORT_S, self.dropped.flush,
                          clock=RosClock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f"{self.plant.path.name}: joints {self.plant.joint_names}, actuated "
            f"{self.plant.actuated_names}, {s['mode']} at T = {s['control_period']} s"
        )
        self.viewer = None
        if s["viewer"]:
            self.viewer, why = open_viewer(self.plant.model, self.plant.data)
            if why:
                self.get_logger().warning(why)
        self.finished = False
        self._started = False
        self._matched_wall = None
        self._waiting_logged = False
        self._maybe_start()

    def _maybe_start(self) -> None:
        """Lockstep start gate: wait for the expected subscribers, then announce state 0."""
        if self._started:
            return
        needed = self.structure["wait_for_subscribers"]
        if needed > 0:
            matched = (self.state_pub.get_subscription_count() >= needed
                       and self.count_publishers(topics.EFFORT_COMMANDS) > 0)
            if matched and not self._node_subscribed():
                matched = False
                if not self._waiting_logged:  # the count is there, the named node is not
                    self._waiting_logged = True
                    self.get_logger().info(
                        f"start gate: {needed} subscriptions on {topics.JOINT_STATES}; waiting "
                        f"for {self.structure['wait_for_node']}'s")
            if not matched:
                self._matched_wall = None
                return
            # A publisher counts a subscription before that reader has matched it back: what
            # goes out in between is lost. Measured: 4 of 26 runs lost 1 to 14 states without
            # a pause, none of 10 with 1 s; START_SETTLE_S after the count is reached.
            if self._matched_wall is None:
                self._matched_wall = time.monotonic()
            if time.monotonic() - self._matched_wall < START_SETTLE_S:
                return
        self._started = True
        self._publish_state()

    def _node_subscribed(self) -> bool:
        """True without ``wait_for_node``, else whether that node subscribes /joint_states."""
        name = self.structure["wait_for_node"]
        return not name or any(
            f"{info.node_namespace.rstrip('/')}/{info.node_name}" == name
            for info in self.get_subscriptions_info_by_topic(topics.JOINT_STATES))

    # -- parameters --------------------------------------------------------------------------
    def _apply(self, changed: dict) -> None:
        self.plant.apply_parameters(self.params.values, changed)

    # -- loop ----------------------------------------------------------------------------------
    def _publish_state(self, tick_clock: bool = True) -> None:
        stamp_ns = self.plant.steps * self.period_ns
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        if tick_clock:  # a re-announced state leaves /clock alone: sim time did not move
            self._clock_msg.clock.sec, self._clock_msg.clock.nanosec = sec, nanosec
            self.clock_pub.publish(self._clock_msg)
        msg = self._state_msg
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
        msg.position = self.plant.measured_position().tolist() + self._locked_position
        msg.velocity = (self.plant.velocity.tolist() + self._locked_zero
                        if self.params["publish_velocity"] else [])
        msg.effort = self.plant.applied_effort.tolist() + self._locked_zero
        self.state_pub.publish(msg)
        self._last_publish_wall = time.monotonic()
        if self.viewer is not None:
            self.viewer.sync()

    def _on_command(self, msg: Float64MultiArray) -> None:
        if not self._started or self.stopped:
            return
        try:
            effort = decode_effort_command(msg, self.plant.n_actuators)
        except SchemaError as err:
            self.dropped.drop(str(err))
            return
        self._last_command_wall = time.monotonic()
        if self.watchdog_active:
            self.watchdog_active = False
            self.get_logger().info("the late command came: lockstep goes on" if self.lockstep
                                   else "commands are back: watchdog released")
        self._command[:] = effort
        if self.lockstep and not self.paused and self._step(effort):
            if self._pause_reached():
                return
            self._publish_state()
            self._check_finished()

    def _pause_reached(self) -> bool:
        """Lockstep: the step just taken crossed ``pause_at``: hold its state unpublished."""
        pause_ns = int(round(self.params["pause_at"] * 1e9))
        stamp_ns = self.plant.steps * self.period_ns
        if not (pause_ns > 0 and stamp_ns - self.period_ns < pause_ns <= stamp_ns):
            return False
        self.paused = True
        self._publish_status()
        self.get_logger().info(f"paused at sim time {self.plant.time:.6f} s (pause_at "
                               f"{self.params['pause_at']} s) until {self.get_name()}/resume")
        return True

    def _on_resume(self, request, response):
        if not self.paused:
            response.success = False
            response.message = f"not paused (sim time {self.plant.time:.6f} s)"
            return response
        self.paused = False
        self._last_command_wall = time.monotonic()  # the pause is no command outage
        self._publish_status()
        self._publish_state()
        self._check_finished()
        response.success = True
        response.message = f"resumed at sim time {self.plant.time:.6f} s"
        return response

    def _step(self, effort: np.ndarray) -> bool:
        """One period with ``effort``; on divergence once more with zero effort (counted), and
        if that diverges too the plant stops. False when it stopped."""
        try:
            self.plant.step(effort)
            return True
        except SimulationDiverged as err:
            self.divergences += 1
            self.get_logger().error(f"{err}: stepping with zero effort instead")
        try:
            self.plant.step(np.zeros(self.plant.n_actuators))
            return True
        except SimulationDiverged as err:
            self.get_logger().fatal(f"{err}: diverged with zero effort too, the plant stops")
            self.finished = self.stopped = True
            self._publish_status()
            return False

    def _check_finished(self) -> None:
        stop = self.structure["stop_after"]
        if stop > 0 and self.plant.time >= stop - 1e-12 and not self.stopped:
            self.stopped = True
            self.finished = self.structure["stop_action"] == "exit"
            self._publish_status()  # the final counters; run_node lingers so they leave
            self.get_logger().info(f"stop_after reached: {self.plant.steps} steps, "
                                   f"t = {self.plant.time:.6f} s; "
                                   + ("exiting" if self.finished else "idle until SIGINT"))

    def _command_age(self) -> float:
        ref = self._last_command_wall
        return float("inf") if ref is None else time.monotonic() - ref

    def _on_resend_timer(self) -> None:
        if not self._started:
            self._maybe_start()
            return
        if self.stopped or self.paused:
            return
        if time.monotonic() - self._last_publish_wall >= self.params["resend_period"]:
            self._publish_state(tick_clock=False)  # same stamp: still waiting for its command
            self.reannounced += 1
        if (not self.watchdog_active and self._last_command_wall is not None
                and self._command_age() > self.params["command_timeout"]):
            self.watchdog_active = True
            self.watchdog_timeouts += 1
            # info: in lockstep a late command costs wall time only, nothing is lost
            self.get_logger().info(
                f"command late (none for {self.params['command_timeout']} s): lockstep waits "
                f"at sim time {self.plant.time:.6f} s; no step is lost")

    def _on_realtime_tick(self) -> None:
        if not self._started:  # the start gate
            self._maybe_start()
            return
        if self.stopped:
            return
        if self._command_age() > self.params["command_timeout"]:
            if not self.watchdog_active:
                self.watchdog_active = True
                self.watchdog_timeouts += 1
                self.get_logger().warning(
                    f"no command for {self.params['command_timeout']} s: applying "
                    f"{self.params['timeout_action']} effort")
            if self.params["timeout_action"] == "zero":
                self._command[:] = 0.0
            else:
                self._command[:] = self.plant.effort
        if self._step(self._command):
            self._publish_state()
            self._check_finished()

    def _publish_status(self) -> None:
        self.status_pub.publish(self.status.encode({
            "stamp": self.plant.time,
            "steps": self.plant.steps,
            "dropped_commands": self.dropped.count,
            "clipped_commands": self.plant.clip_count,
            "watchdog_timeouts": self.watchdog_timeouts,
            "watchdog_active": float(self.watchdog_active),
            "reannounced": self.reannounced,
            "divergences": self.divergences,
            "paused": float(self.paused),
        }))

    def _payload_now(self, name: str, response):
        """``name`` (payload_attach_time or payload_drop_time) set to the next step's sim time,
        through the parameter (validated, in the bag's /parameter_events)."""
        now = self.plant.time
        (result,) = self.set_parameters([Parameter(name, Parameter.Type.DOUBLE, now)])
        response.success = result.successful
        response.message = (f"{name} = {now:.6f} s" if result.successful
                            else f"refused: {result.reason}")
        return response

    def _on_attach_payload(self, request, response):
        return self._payload_now("payload_attach_time", response)

    def _on_drop_payload(self, request, response):
        return self._payload_now("payload_drop_time", response)

    def _on_reset(self, request, response):
        self.plant.reset()
        self.paused = False
        self._command[:] = 0.0
        self._publish_state()
        response.success = True
        response.message = f"reset to t = 0, q = {self.plant.position.tolist()}"
        return response

    def destroy_node(self):
        self.dropped.flush()  # the final count
        if self.viewer is not None:
            self.viewer.close()
        return super().destroy_node()


def main(args=None) -> int:
    return run_node(PlantNode, args)


if __name__ == "__main__":
    sys.exit(main())
