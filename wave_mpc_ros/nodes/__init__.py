"""rclpy nodes: thin adapters (parameters in, messages <-> arrays, call the core)."""
