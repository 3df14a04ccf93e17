"""The simulator service: the pybullet world, the six behaviors and the tutor on the bus."""
