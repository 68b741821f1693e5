"""observer_node: the per-joint Kalman observer (``observer.JointObserver``, report appendix F)
between the plant's encoder positions and the controller.

Subscribes ``/joint_states``: positions (trusted) and the effort field, the effort applied over
the period that ended at the stamp, which is the observer's input (atomic with the
measurement, after the plant's clipping; the same input runner.py gives the core). The
command topic is not read: in lockstep a command and the next state travel on different topics,
so their order is not guaranteed. The message's velocity is ignored unless
``use_measured_velocity``.

Publishes ``/observer/joint_states`` (JointState of the model's actuated joints): exactly one
estimate per accepted measurement, carrying the measurement's header (stamp t_k), holding the
estimate (q, q') at t_k and the effort read. The controller remapped onto it pairs it with the
reference of stamp t_k as it would the plant's state.

A state re-announced with the stamp already estimated (a lockstep plant waiting for its
command) gets the same estimate again, without a second update. Malformed joint states (a joint
missing, wrong lengths, values NaN, Inf or beyond ``MAX_ABS_VALUE``) are dropped and counted,
the count logged at most once per ``DROP_REPORT_S``. A stamp earlier than
the last one means the plant was reset: the observer restarts from that measurement.
"""
from __future__ import annotations

import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState

from msgs_schema import qos, topics
from msgs_schema.layouts import SchemaError
from msgs_schema.lockstep import time_msg_ns
from msgs_schema.validation import DROP_REPORT_S, DropCounter, JointStateReader
from msgs_schema.runtime import run_node
from msgs_schema.parameters import ParameterSet, ParameterSpec
from msgs_schema.robot_descriptions import MODEL_HELP, model_error

from ..estimation.observer import (
    REPORT_MEASUREMENT_VARIANCE, REPORT_POLE, REPORT_PROCESS_VARIANCE, JointObserver, model_defaults,
    observer_gain,
)

def _positive(name):
    return lambda values: next((f"{name}: {v} must be > 0" for v in values if not v > 0), None)


def _negative(name):
    return lambda values: next(
        (f"{name}: {v} must be < 0 (a stable continuous pole)" for v in values if not v < 0), None
    )


class ObserverNode(Node):
    def __init__(self, **kwargs):
        super().__init__("observer", **kwargs)
        fixed = ParameterSet(self, [
            ParameterSpec("model", "string", "xy_table", MODEL_HELP + ": the joints"
                          " (actuated, actuator order) and the default inertia and friction",
                          read_only=True, check=model_error),
            ParameterSpec("control_period", "double", 1e-3, "sample time T of the measurements"
                          " [s]", low=1e-6, high=10.0, read_only=True),
        ])
        self.period = fixed["control_period"]
        self.joints, model_inertia, model_friction = model_defaults(fixed["model"])
        n = self.n = len(self.joints)
        joints = lambda: n  # noqa: E731 (array length of every per-joint parameter)
        self.params = ParameterSet(self, [
            ParameterSpec("gain_method", "string", "poles", "observer gain from filter poles"
                          " or from the variances through the discrete Riccati equation",
                          choices=("poles", "riccati")),
            ParameterSpec("filter_pole_real", "double_array", [REPORT_POLE[0]] * n,
                          "real part of each joint's continuous pole pair, mapped by exp(sT)"
                          " [1/s]", length=joints, allow_empty=False,
                          check=_negative("filter_pole_real")),
            ParameterSpec("filter_pole_imag", "double_array", [REPORT_POLE[1]] * n,
                          "imaginary part of the pole pair, [0, pi/T) [rad/s]", low=0.0,
                          length=joints, allow_empty=False),
            ParameterSpec("measurement_variance", "double_array", [REPORT_MEASUREMENT_VARIANCE] * n,
                          "position measurement variance per joint [rad^2 or m^2]",
                          length=joints, allow_empty=False,
                          check=_positive("measurement_variance")),
            ParameterSpec("process_variance", "double_array", [REPORT_PROCESS_VARIANCE] * n,
                          "variance of the acceleration error held over a period"
                          " [(rad/s^2)^2]", length=joints, allow_empty=False,
                          check=_positive("process_variance")),
            ParameterSpec("inertia", "double_array", model_inertia.tolist(), "model inertia"
                          " a_i per joint, input gain 1/a_i (default: the MJCF's M(q0)"
                          " diagonal) [kg m^2 or kg]", length=joints, check=_positive("inertia")),
            ParameterSpec("friction", "double_array", model_friction.tolist(), "model Coulomb"
                          " friction f_i per joint (default: the MJCF's frictionloss)"
                          " [N m or N]", low=0.0, length=joints),
            ParameterSpec("use_measured_velocity", "bool", False, "take the joint state's"
                          " velocity as the velocity instead of estimating it"),
        ], check_all=self._check, on_change=self._apply)
        values = self.params.values
        self.observer = JointObserver.from_parameters({**fixed.values, **values})
        # one reader per choice of use_measured_velocity (a run-time parameter)
        self._readers = {measured: JointStateReader(
            self.joints, ("position", "velocity", "effort") if measured else ("position", "effort"))
            for measured in (False, True)}
        self._last_stamp: int | None = None
        self._period_warned = False
        self._out: JointState | None = None
        self.dropped = DropCounter(self.get_logger().warning, "joint states")
        self.create_timer(DROP_REPORT_S, self.dropped.flush,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.published = 0
        self.pub = self.create_publisher(JointState, topics.OBSERVER_JOINT_STATES, qos.LOOP)
        self.sub = self.create_subscription(JointState, topics.JOINT_STATES, self._on_state, qos.LOOP)
        self.get_logger().info(
            f"observing {self.joints} at T = {self.period} s, gain {values['gain_method']}:"
            f" {self.observer.gain.tolist()}"
        )

    # -- parameters ------------------------------------------------------------------------------
    def _check(self, values):
        try:
            observer_gain(self.period, values)
        except ValueError as exc:
            return str(exc)
        return None

    def _apply(self, changed: dict) -> None:
        values = self.params.values
        self.observer.set_gain(observer_gain(self.period, values))
        self.observer.set_model(values["inertia"], values["friction"])

    # -- measurements ----------------------------------------------------------------------------
    def _on_state(self, msg: JointState) -> None:
        measured = self.params["use_measured_velocity"]
        try:
            values = self._readers[measured].read(msg)
        except SchemaError as err:
            return self.dropped.drop(str(err))
        stamp = time_msg_ns(msg.header.stamp)
        if stamp == self._last_stamp and self._out is not None:
            self.pub.publish(self._out)  # re-announced: the estimate of that stamp again
            return None
        if self._last_stamp is not None and stamp < self._last_stamp:
            self.get_logger().info("stamp went back: plant reset, observer restarted")
            self.observer.reset()
        elif self._last_stamp is not None and not self._period_warned:
            step = (stamp - self._last_stamp) * 1e-9
            if abs(step - self.period) > 1e-6 * self.period + 1e-9:
                self._period_warned = True
                self.get_logger().warning(
                    f"stamps {step:.9g} s apart, control_period is {self.period} s: the model"
                    " assumes control_period"
                )
        self._last_stamp = stamp
        effort = values["effort"]
        q_hat, dq_hat = self.observer.update(values["position"], effort,
                                             values["velocity"] if measured else None)
        out = self._out
        if out is None:  # one message, refilled at each estimate
            out = self._out = JointState()
            out.name = self.joints
        out.header = msg.header
        out.position = q_hat.tolist()
        out.velocity = dq_hat.tolist()
        out.effort = effort.tolist()
        self.pub.publish(out)
        self.published += 1

    def destroy_node(self):
        self.dropped.flush()  # the final count
        return super().destroy_node()


def main(args=None) -> int:
    return run_node(ObserverNode, args)


if __name__ == "__main__":
    sys.exit(main())
