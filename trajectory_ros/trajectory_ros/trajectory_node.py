"""trajectory_node: the reference (q_d, q_d', q_d'') on /reference, one message per joint state.

In lockstep the plant publishes state k with stamp t_k and waits for the command answering it;
the controller needs the reference of that same stamp. So the node is driven by /joint_states,
not by a timer or /clock: for each joint state it evaluates the generator (``generators``) at
the state's stamp and publishes the reference carrying that stamp; a re-announced state gets the
same reference again. It reads no clock of its own, so ``use_sim_time`` does not matter to it.

``publish_ahead`` (default on): with state k it also publishes the reference of the next stamp
t_k + (t_k - t_{k-1}), so that it waits at the controller when state k+1 arrives and the
trajectory leaves the loop's critical path (plant -> controller -> plant); state k+1 then gets
no second copy. A state whose stamp was not foreseen (the first, a reset, a changed period) is
answered as without look-ahead. Malformed states (joints missing, positions not one per name,
values NaN, Inf or beyond ``MAX_ABS_VALUE``) get no reference; they are counted and the count
logged at most once per ``DROP_REPORT_S``.

Parameters: ``trajectory`` and ``model`` (read-only), the generator's data (declared from its
defaults for that model), ``start_time`` and ``time_scale``. A run-time change is applied from
the next reference published on when the reference position stays continuous (``Schedule.replaced``
re-phases it), otherwise refused with the reason and the running reference kept.
"""
from __future__ import annotations

import sys
from typing import Any, Mapping, Optional

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from msgs_schema import qos, topics
from msgs_schema.layouts import Encoder, SchemaError, reference_layout
from msgs_schema.validation import DROP_REPORT_S, DropCounter, JointStateReader
from msgs_schema.runtime import run_node
from msgs_schema.parameters import ParameterSet, ParameterSpec
from msgs_schema.lockstep import ns_seconds, time_msg_ns
from msgs_schema.values import kind_of
from msgs_schema.robot_descriptions import MODEL_HELP, model_error

from .generators import TRAJECTORIES, Schedule, default_data, make_trajectory


SELECTION = [
    ParameterSpec("trajectory", "string", "tr_circle", "reference generator", read_only=True,
                  choices=tuple(TRAJECTORIES)),
    ParameterSpec("model", "string", "tr_robot",
                  MODEL_HELP + ": joint names, limits and kinematics",
                  read_only=True,
                  check=model_error),
]
TIMING = [
    ParameterSpec("start_time", "double", 0.0,
                  "stamp (s) at which the generator's clock starts; before it the reference holds "
                  "the start point at rest"),
    ParameterSpec("publish_ahead", "bool", True,
                  "also publish the reference of the next stamp with each state (takes the "
                  "trajectory off the loop's critical path)"),
    ParameterSpec("time_scale", "double", 1.0,
                  "generator time per second of stamp, >= 0 (0 pauses, 0.5 runs at half speed)"),
]


class TrajectoryNode(Node):
    """Publishes the reference of each joint-state stamp."""

    def __init__(self, **kwargs):
        super().__init__("trajectory", **kwargs)
        selection = ParameterSet(self, SELECTION)
        self.trajectory_name, self.model = selection["trajectory"], selection["model"]
        defaults = default_data(self.trajectory_name, self.model)
        descriptions = TRAJECTORIES[self.trajectory_name].PARAMETERS
        specs = [
            ParameterSpec(key, kind_of(value), value, descriptions[key]) for key, value in defaults.items()
        ]
        self._data_keys = list(defaults)
        self.schedule: Optional[Schedule] = None
        self._data: Optional[dict] = None
        self._pending: Optional[tuple[Schedule, dict]] = None
        self.last_stamp: Optional[float] = None  # of the latest reference published
        self._last_state_ns: Optional[int] = None
        self._ahead_ns: Optional[int] = None  # stamp of the reference published ahead
        self.dropped = DropCounter(self.get_logger().warning, "joint states")
        self.create_timer(DROP_REPORT_S, self.dropped.flush,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.published = 0
        self.parameters = ParameterSet(
            self, specs + TIMING, check_all=self._prepare, on_change=self._apply
        )
        self.schedule, self._data = self._pending
        self.joint_names = self.schedule.trajectory.joint_names
        self._reader = JointStateReader(self.joint_names, ("position",),
                                        optional=("velocity", "effort"))
        self._encoder = Encoder(reference_layout(len(self.joint_names)))
        self._publisher = self.create_publisher(Float64MultiArray, topics.REFERENCE, qos.LOOP)
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joint_state, qos.LOOP)
        self.get_logger().info(
            f"{self.trajectory_name} for {self.model} ({', '.join(self.joint_names)}), duration "
            f"{self.schedule.trajectory.duration:g} s: one {topics.REFERENCE} per "
            f"{topics.JOINT_STATES} stamp"
        )

    def _prepare(self, candidate: Mapping[str, Any]) -> Optional[str]:
        """Cross-parameter check: build the schedule the candidate values give, or the reason."""
        data = {key: candidate[key] for key in self._data_keys}
        try:
            if self.schedule is None:
                schedule = Schedule.from_parameters(
                    {**candidate, "trajectory": self.trajectory_name, "model": self.model})
            else:
                trajectory = (self.schedule.trajectory if data == self._data else
                              make_trajectory(self.trajectory_name, self.model, **data))
                schedule = self.schedule.replaced(trajectory, candidate["start_time"],
                                                  candidate["time_scale"], self.last_stamp)
        except ValueError as error:
            return str(error)
        self._pending = (schedule, data)
        return None

    def _apply(self, changed: dict) -> None:
        self.schedule, self._data = self._pending
        self.get_logger().info(
            f"reference changed ({', '.join(changed)}), generator time offset "
            f"{self.schedule.offset:.6g} s"
        )

    def _on_joint_state(self, msg: JointState) -> None:
        try:
            self._reader.read(msg)
        except SchemaError as error:
            self.dropped.drop(str(error))
            return
        stamp_ns = time_msg_ns(msg.header.stamp)
        last_ns, self._last_state_ns = self._last_state_ns, stamp_ns
        if stamp_ns != self._ahead_ns and not self._publish(stamp_ns):
            return
        if self.parameters["publish_ahead"] and last_ns is not None and stamp_ns > last_ns:
            self._ahead_ns = 2 * stamp_ns - last_ns
            self._publish(self._ahead_ns, count_failure=False)

    def _publish(self, stamp_ns: int, count_failure: bool = True) -> bool:
        """The reference of ``stamp_ns``, its stamp converted as every node converts it."""
        stamp = ns_seconds(stamp_ns)
        try:
            q, dq, ddq = self.schedule(stamp)
        except ValueError as error:
            if count_failure:
                self.dropped.drop(f"no reference at t = {stamp:.6f} s: {error}")
            return False
        self._publisher.publish(
            self._encoder.encode({"stamp": stamp, "position": q, "velocity": dq, "acceleration": ddq})
        )
        self.last_stamp = stamp
        self.published += 1
        return True

    def destroy_node(self):
        self.dropped.flush()  # the final count
        return super().destroy_node()


def main(args=None) -> int:
    return run_node(TrajectoryNode, args)


if __name__ == "__main__":
    sys.exit(main())
