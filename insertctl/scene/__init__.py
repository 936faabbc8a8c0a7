"""The pybullet scene: client, robot, hand, object, hole and sensors."""
