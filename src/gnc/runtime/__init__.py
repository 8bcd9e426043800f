"""The built-in simulated rover: world, kinematics, sensors, estimation and health."""
