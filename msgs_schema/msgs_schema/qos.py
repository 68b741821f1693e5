"""QoS profiles of the project's topics.

Every loop topic is reliable, volatile, keep-last 10000. A reliable writer keeps its last
`depth` samples for readers that have not acknowledged them: in lockstep the loop nodes answer
one message at a time, but a recorder under load lags behind the loop, and with depth 100 it was
measured to lose 32 of 2001 controller states (a loop at 500 cycles/s, both cores busy). 10000
samples (10 s at 1 kHz; a few MB per writer) keep every message, and let a burst (a faulty
publisher) queue instead of overwriting, so every malformed message reaches the node that
counts it.
A late subscriber needs no history because the plant re-announces its state.
"""
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy, DurabilityPolicy

LOOP = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""Joint states, references, effort commands, controller and observer state."""

CLOCK = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""/clock: reliable and as deep as the loop topics, so that sim time never skips a tick for a
reader that lags (with depth 10 a recorder stalled under load lost 2 of 2001 ticks)."""

LATEST = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""A subscription that wants only the newest message (the realtime plant's effort commands: a
zero-order hold applies the latest one, so a backlog of older ones is never worth taking).
Matches the LOOP publishers (the depth is no part of QoS compatibility)."""

RECENT = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=4,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""The few newest: a controller's /reference beside its ``LATEST`` /joint_states
(``latest_state_only``). The newest state's reference and the one published ahead of the next
are among the last four; a controller behind the plant then skips stale references as it skips
stale states. With the references in a deep queue, a controller that fell behind under load
took the newest state and a reference from seconds back: it paired the state only once that
reference came, its answers lagged, and the realtime loop diverged (seen after a restart, with
the suite, a CPU hog and other work on the two cores)."""
