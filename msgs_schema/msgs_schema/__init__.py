"""Topic names, QoS profiles and Float64MultiArray layouts shared by every node of the project."""
