"""What every node process shares, the only part of bob_description that imports rclpy: how a node
runs and stops, Bob's /tf tree."""
