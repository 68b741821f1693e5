"""The rclpy nodes: thin shells over the core objects, and the component container."""
