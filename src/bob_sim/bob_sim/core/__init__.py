"""The ROS-free simulator core: the world, BobSimulator, goals, where a reference lies and strikes,
scripts, configs from YAML."""
