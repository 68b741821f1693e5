"""controller_node: one control law (adaptive computed torque or the PID family) on ROS 2 topics.

Parameters fixed for the node's life (read-only: choosing another law or model needs a
restart; the law's state is not carried across): ``controller`` (one of ``LAWS``), ``model`` (a
model name or an MJCF path: the controller's model, the file the plant simulates),
``control_period`` (s), ``latest_state_only`` (realtime: keep only the newest joint state and
the few newest references, ``qos.LATEST`` and ``qos.RECENT``, so that a controller slower than
the plant answers the present, never a backlog), ``joints`` (the joints it drives, in the
order of its commands, as JointGroupEffortController's ``joints``: each of the model's joints
once; default: the model's joints in model order; a name the model lacks is refused at
start-up with the reason). Then one parameter per field of the chosen law's gains dataclass,
with its description and range; every set (at start-up and at run time) is checked by the law's
``validate_gains`` and refused with the reason, keeping the old values. Accepted values apply at
the next step.

``effort_limit`` (per joint or one for all, settable at run time; default: the MJCF actuators'
ctrlrange, 1e9 where none) is the actuators' limit the PID family's anti-windup conditions its
integral on; the command is sent as the law computes it.

Subscribes ``/joint_states`` (remappable, e.g. to ``/observer/joint_states``; the law's joints
are picked by name, in any order, among any others; only laws with an estimator read the
effort field, as the applied effort, and where a state has none, as many drivers publish,
they take the controller's own last effort instead (said once, at the first such state): the
applied effort where the drive applies the command unclipped) and ``/reference`` (reference
layout, the model's joint order). Publishes ``/effort_controller/commands`` (one command per
joint of ``joints``, in that order: the law's effort divided by the actuator's gear,
``model.transmission.Transmission``, as the in-process runner sends it) and
``/controller/state`` (the model's joint order, as the gains).

Lockstep: exactly one command per state stamp, computed once the reference with that stamp has
arrived; the pairing by integer-nanosecond stamp, eviction, re-announce and restart rules are
``msgs_schema.lockstep.Lockstep`` (tested there on sequences), the step itself
``laws.stepping.LawStepper`` (a failed step gives no command and is counted and logged with
its reason; the law's state is as before it). Malformed joint states and references (wrong names or sizes, values NaN, Inf or beyond
``MAX_ABS_VALUE``) are dropped and counted; the counts are logged with the last reason at most
once per ``DROP_REPORT_S`` (a log line costs more than the check).
"""
from __future__ import annotations

import re
import sys
from typing import Optional

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from msgs_schema import qos, topics
from msgs_schema.layouts import (
    MAX_ABS_VALUE, Encoder, SchemaError, controller_state_layout, reference_layout,
)
from msgs_schema.lockstep import BUFFERED, Lockstep, ns_seconds, seconds_ns, time_msg_ns
from msgs_schema.runtime import run_node
from msgs_schema.parameters import ParameterSet, ParameterSpec
from msgs_schema.validation import DROP_REPORT_S, DropCounter, JointStateReader
from msgs_schema.values import per_joint
from msgs_schema.robot_descriptions import MODEL_HELP, model_error

from ..build import LAWS, build_law, effort_limit_spec, gain_fields, make_gains
from ..laws.stepping import LawStepper
from ..model.robot_model import RobotModel
from ..model.transmission import Transmission, joints_error


def _structure_specs() -> list[ParameterSpec]:
    return [
        ParameterSpec("controller", "string", "composite", "control law (read-only: a change "
                      "needs a restart)", choices=tuple(LAWS), read_only=True),
        ParameterSpec("model", "string", "tr_robot", MODEL_HELP, read_only=True,
                      check=model_error),
        ParameterSpec("control_period", "double", 0.001, "control period T (s) the law is "
                      "discretised at", low=1e-5, high=1.0, read_only=True),
        ParameterSpec("latest_state_only", "bool", False, "take only the newest joint state "
                      "and the four newest references (realtime plant: a controller that falls "
                      "behind skips stale inputs instead of answering a backlog); off for "
                      "lockstep, where every state counts", read_only=True),
    ]


def gain_specs(gains_type, n: int) -> list[ParameterSpec]:
    """One parameter per field of a gains dataclass (``build.gain_fields``)."""
    return [ParameterSpec(f.name, f.kind, f.default, f.description, low=f.low, high=f.high,
                          read_only=f.read_only, choices=f.choices)
            for f in gain_fields(gains_type, n)]


def parameter_summary(names, reference: str) -> str:
    """The start-up line of the parameters a: their number, where they come from, and each one
    numbered in the order ``a0``, ``p0``, ``gamma``, ``lower`` and ``upper`` take them, a
    combination of standard parameters by its first term and the count of the others
    (``1 Izz_shoulder_pan_joint +11``; the whole sums are ``law.parameter_names``)."""
    def compact(name: str) -> str:
        terms = re.split(r" [+-] ", name)
        return terms[0] + (f" +{len(terms) - 1}" if len(terms) > 1 else "")

    listed = ", ".join(f"{i} {compact(name)}" for i, name in enumerate(names, 1))
    return f"{len(names)} parameters a ({reference}): {listed}"


class ControllerNode(Node):
    """The controller on the ROS graph; see the module docstring."""

    def __init__(self, **kwargs):
        # driven by the stamps of its input, it reads no clock: no use_sim_time, so no /clock
        # subscription (one take less per cycle)
        super().__init__("controller", **kwargs)
        structure = ParameterSet(self, _structure_specs())
        self.law_name = structure["controller"]
        self.law_type, self.gains_type = LAWS[self.law_name]
        self.dt = structure["control_period"]
        self.robot = RobotModel(structure["model"])
        model_joints = self.robot.joint_names
        joints = ParameterSet(self, [ParameterSpec(
            "joints", "string_array", list(model_joints), "the joints driven, in the order of "
            "the commands (as JointGroupEffortController's joints): each of the model's joints "
            "once (read-only)", read_only=True, check=lambda v: joints_error(v, model_joints))])
        self._transmission = Transmission.of_model(self.robot.mj_model, model_joints,
                                                   joints["joints"], label=self.robot.path.name)
        n = self.robot.n
        limit = effort_limit_spec(self.robot)
        self.gains = ParameterSet(self, [*gain_specs(self.gains_type, n), ParameterSpec(
            limit.name, limit.kind, limit.default, limit.description, low=limit.low,
            high=limit.high)],
            check_all=self._check_gains, on_change=self._on_gains)
        self.law = build_law({**structure.values, **self.gains.values}, self.robot)
        self.stepper = LawStepper(self.law)

        warn = self.get_logger().warning
        self.dropped_states = DropCounter(warn, "joint states")
        self.dropped_references = DropCounter(warn, "references")
        self.taken = {"states": 0, "references": 0}
        """Well-formed inputs handed to the matcher: with the unmatched drops they say which
        side of the pairing is missing (a reference topic with no publisher, a stalled one)."""
        self.unmatched = DropCounter(warn, "unmatched states or references (buffer full)",
                                     context=self._pairing_context)
        self.create_timer(DROP_REPORT_S, self._report_drops, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.lockstep = Lockstep(BUFFERED, evicted=self.unmatched.drop)
        self._reader = JointStateReader(
            model_joints, ("position", "velocity"),
            optional=("effort",) if self.law.has_estimator else ())
        self._last_effort = np.zeros(n)
        """The law's last effort: the applied effort of a law that needs one where a state has
        no effort field (``_effortless``: said once)."""
        self._effortless = False
        self._reference_layout = reference_layout(n)
        law = self.law
        self._state_encoder = Encoder(controller_state_layout(
            n, law.parameter_estimate.size, law.gain.size, law.has_estimator))
        self._state_values = {"stamp": 0.0, "position_error": np.zeros(n),
                              "velocity_error": np.zeros(n), "gain_matrix_norm": (),
                              "prediction_error": ()}
        self._command = Float64MultiArray()
        latest = structure["latest_state_only"]
        self.command_pub = self.create_publisher(Float64MultiArray, topics.EFFORT_COMMANDS, qos.LOOP)
        self.state_pub = self.create_publisher(Float64MultiArray, topics.CONTROLLER_STATE, qos.LOOP)
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joint_state,
                                 qos.LATEST if latest else qos.LOOP)
        self._reference_sub = self.create_subscription(
            Float64MultiArray, topics.REFERENCE, self._on_reference,
            qos.RECENT if latest else qos.LOOP)
        self.create_service(Trigger, "~/reset", self._on_reset)
        if law.tunes_gains:
            self.create_service(Trigger, "~/reset_gains", self._on_reset_gains)
        regressor = getattr(law, "regressor", None)
        commanded, gear = self._transmission.joints, self._transmission.gear
        self.get_logger().info(
            f"{self.law_name} on {self.robot.path.name} (joints {', '.join(model_joints)}"
            + ("" if commanded == model_joints else f"; commands to {', '.join(commanded)}")
            + ("" if np.all(gear == 1.0) else f"; commands = effort / gear {gear.tolist()}")
            + f") at T = {self.dt} s"
            + ("" if regressor is None else
               "; " + parameter_summary(regressor.names, regressor.structure.reference)))

    # -- parameters --------------------------------------------------------------------------
    def _effort_limit(self, values: dict) -> np.ndarray:
        return per_joint("effort_limit", values["effort_limit"], self.robot.n)

    def _check_gains(self, candidate: dict) -> Optional[str]:
        try:
            warning = self.law_type.validate_gains(make_gains(self.gains_type, candidate),
                                                   self.robot, self.dt)
            self._effort_limit(candidate)
        except (ValueError, TypeError) as err:
            return str(err)
        if warning:
            self.get_logger().warning(str(warning))
        return None

    def _on_gains(self, changed: dict) -> None:
        self.stepper.pending = self._apply_parameters
        self.get_logger().info(f"gains {', '.join(sorted(changed))} accepted: applied at the next step")

    def _apply_parameters(self, law) -> None:
        law.set_gains(make_gains(self.gains_type, self.gains.values))
        law.set_effort_limit(self._effort_limit(self.gains.values))

    @property
    def steps(self) -> int:
        return self.stepper.steps

    @property
    def failed(self) -> int:
        return self.stepper.failed

    # -- inputs ------------------------------------------------------------------------------
    def _report_drops(self) -> None:
        for counter in (self.dropped_states, self.dropped_references, self.unmatched):
            counter.flush()

    def _pairing_context(self) -> str:
        states, references = self.lockstep.waiting
        return (f"{self.taken['states']} states and {self.taken['references']} references taken "
                f"so far, {states} and {references} waiting; {topics.REFERENCE} has "
                f"{self._reference_sub.get_publisher_count()} publishers")

    def destroy_node(self):
        self._report_drops()  # the final counts
        return super().destroy_node()

    def _parse_state(self, msg: JointState) -> Optional[tuple]:
        """(q, q', applied effort) of a state: the effort None for a law that reads none, or
        where the state has no effort field (then ``_step`` takes the last effort)."""
        try:
            values = self._reader.read(msg)
        except SchemaError as err:
            self.dropped_states.drop(str(err))
            return None
        effort = None
        if self.law.has_estimator:
            if len(msg.effort):
                effort = values["effort"].copy()
            elif not self._effortless:
                self._effortless = True
                self.get_logger().info(
                    f"joint states without an effort field: the {self.law_name} law takes its "
                    "own last effort as the applied effort (the applied one where the drive "
                    "applies the command unclipped)")
        return values["position"].copy(), values["velocity"].copy(), effort

    def _on_joint_state(self, msg: JointState) -> None:
        state = self._parse_state(msg)
        if state is None:
            return
        self.taken["states"] += 1
        self._act(self.lockstep.state(time_msg_ns(msg.header.stamp), state))

    def _on_reference(self, msg: Float64MultiArray) -> None:
        try:
            fields_ = self._reference_layout.decode(msg, MAX_ABS_VALUE)
        except SchemaError as err:
            self.dropped_references.drop(str(err))
            return
        self.taken["references"] += 1
        self._act(self.lockstep.reference(
            seconds_ns(float(fields_["stamp"][0])),
            (fields_["position"], fields_["velocity"], fields_["acceleration"])))

    def _act(self, decision) -> None:
        if decision.restart:
            self.law.reset()
            self._last_effort[:] = 0.0  # the plant reset: nothing applied before its state 0
            self.get_logger().info(f"stamp went back to {ns_seconds(self.lockstep.latest_state):.6f} s:"
                                   " plant reset, law restarted")
        if decision.resend:  # delivered: a subscriber matched before the publish
            self.lockstep.resent(self.command_pub.get_subscription_count() > 0)
            self.command_pub.publish(self._command)
        if decision.step is not None:
            self._step(decision.step)

    # -- control -----------------------------------------------------------------------------
    def _on_reset(self, request, response):
        """~/reset: the law back to its initial estimates and gains (std_srvs/Trigger)."""
        self.law.reset()
        response.success, response.message = True, f"{self.law_name}: initial state restored"
        return response

    def _on_reset_gains(self, request, response):
        """~/reset_gains: the tuned gains (Choi's K^, Nicosia-Tomei's l1^) back to their
        initial values, the rest of the law's state kept."""
        self.law.reset_gains()
        response.success = True
        response.message = f"{self.law_name}: tuned gains reset to {self.law.gain.tolist()}"
        return response

    def _step(self, pair) -> None:
        (q, dq, effort), (q_d, dq_d, ddq_d) = pair.state, pair.reference
        if effort is None and self.law.has_estimator:
            effort = self._last_effort
        u = self.stepper(q, dq, q_d, dq_d, ddq_d, effort)
        if u is None:  # the law's state is as before the step
            self.get_logger().error(
                f"no command for t = {ns_seconds(pair.stamp):.6f} s (failure {self.stepper.failed}): "
                f"{self.stepper.last_failure}", throttle_duration_sec=1.0)
            return
        np.copyto(self._last_effort, u)
        self._command.data = self._transmission.command(u).tolist()
        self.lockstep.answered(pair.stamp, self.command_pub.get_subscription_count() > 0)
        self.command_pub.publish(self._command)
        self._publish_state(ns_seconds(pair.stamp), q, dq, q_d, dq_d)

    def _publish_state(self, stamp, q, dq, q_d, dq_d) -> None:
        values, law = self._state_values, self.law
        values["stamp"] = stamp
        np.subtract(q, q_d, out=values["position_error"])
        np.subtract(dq, dq_d, out=values["velocity_error"])
        values["sliding_variable"], values["effort"] = law.sliding_variable, law.effort
        values["parameter_estimate"], values["gain"] = law.parameter_estimate, law.gain
        if law.has_estimator:
            values["gain_matrix_norm"] = law.gain_matrix_norm
            values["prediction_error"] = law.prediction_error
        self.state_pub.publish(self._state_encoder.encode(values))


def main(args=None) -> int:
    return run_node(ControllerNode, args)


if __name__ == "__main__":
    sys.exit(main())
