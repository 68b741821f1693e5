"""Default topic and service names (each remappable with ``-r old:=new``)."""

JOINT_STATES = "/joint_states"
"""sensor_msgs/JointState, as ros2_control's joint_state_broadcaster publishes it."""
CLOCK = "/clock"
"""rosgraph_msgs/Clock, published by the plant, for whatever reads sim time (a node with
``use_sim_time``, wait_sim_time, the bag); trajectory and controller are driven by the stamps of
/joint_states and read no clock, so they run without use_sim_time and take no /clock (one take
less per cycle)."""
EFFORT_COMMANDS = "/effort_controller/commands"
"""std_msgs/Float64MultiArray, one effort per actuated joint in joint order, no layout
(what ros2_control's JointGroupEffortController takes)."""
REFERENCE = "/reference"
"""std_msgs/Float64MultiArray with the reference layout (stamp, position, velocity, acceleration)."""
CONTROLLER_STATE = "/controller/state"
"""std_msgs/Float64MultiArray with the controller-state layout."""
OBSERVER_JOINT_STATES = "/observer/joint_states"
"""sensor_msgs/JointState estimated by the observer node."""
PLANT_RESET = "~/reset"
"""std_srvs/Trigger on the plant node."""
PLANT_RESUME = "~/resume"
"""std_srvs/Trigger on the plant node: a lockstep plant paused at its ``pause_at`` goes on."""
PLANT_ATTACH_PAYLOAD = "~/attach_payload"
"""std_srvs/Trigger on the plant node: the payload is picked up at the next step (its
``payload_attach_time`` set to the current sim time)."""
PLANT_DROP_PAYLOAD = "~/drop_payload"
"""std_srvs/Trigger on the plant node: the payload is dropped at the next step."""
PLANT_STATUS = "/plant/status"
"""std_msgs/Float64MultiArray with the plant-status layout (steps, drops, clips, watchdog)."""
PARAMETER_EVENTS = "/parameter_events"
"""rcl_interfaces/ParameterEvent, published by every node when a parameter changes."""
ROSOUT = "/rosout"
"""rcl_interfaces/Log, every node's log."""

TOPIC_TYPES = {
    JOINT_STATES: "sensor_msgs/msg/JointState",
    CLOCK: "rosgraph_msgs/msg/Clock",
    EFFORT_COMMANDS: "std_msgs/msg/Float64MultiArray",
    REFERENCE: "std_msgs/msg/Float64MultiArray",
    CONTROLLER_STATE: "std_msgs/msg/Float64MultiArray",
    OBSERVER_JOINT_STATES: "sensor_msgs/msg/JointState",
    PLANT_STATUS: "std_msgs/msg/Float64MultiArray",
    PARAMETER_EVENTS: "rcl_interfaces/msg/ParameterEvent",
    ROSOUT: "rcl_interfaces/msg/Log",
}
"""Every topic of the project and of the graph it records, with its type."""
