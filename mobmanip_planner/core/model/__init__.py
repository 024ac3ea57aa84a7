"""Robot models: the interface the law uses (``robot_model``), the paper's robot, the index (9)-(10)."""
