"""BVH motion capture -> a Bob clip, a module per stage, with its quality report and picture."""
