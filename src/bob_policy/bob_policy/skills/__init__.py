"""Run time, ROS-free: controllers, the skill manager, policy sets, the styles' one-hot skills."""
