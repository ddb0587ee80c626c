"""Policy checkpoints: the folder's format, shipped policies by name, a checkpoint loaded for use."""
