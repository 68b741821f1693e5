"""QoS profiles of the project's topics.

Every loop topic is reliable with a shallow keep-last history: in lockstep nothing may be lost,
and a late subscriber needs no history because the plant re-announces its state.
"""
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy, DurabilityPolicy

LOOP = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""Joint states, references, effort commands, controller and observer state."""

CLOCK = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""/clock: reliable, so that lockstep sim time never skips a tick."""
