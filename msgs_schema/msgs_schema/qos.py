"""QoS profiles of the project's topics.

Every loop topic is reliable, volatile, keep-last 100: in lockstep one message is in flight at a
time, so nothing is lost; the depth lets a burst (a faulty publisher, a slow subscriber under
load) queue instead of overwriting, so every malformed message reaches the node that counts it.
A late subscriber needs no history because the plant re-announces its state.
"""
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy, DurabilityPolicy

LOOP = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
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
