"""rosbag2 bags: recording and reading, bag-info, bag-diff, drawing a run from its bag."""
