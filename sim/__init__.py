"""The pybullet world, robot, objects, behaviors and tutor: usable without the bus."""
