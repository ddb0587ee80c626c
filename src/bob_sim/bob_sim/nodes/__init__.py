"""The ROS 2 nodes (simulator, recorder, script) and the graph they share: the topic table, message
conversion."""
