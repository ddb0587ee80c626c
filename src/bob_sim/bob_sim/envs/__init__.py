"""Vectorized training environments: many Bob worlds stepped together, ROS-free.

Training never goes through topics; it runs these in-process. The policy node
builds its observations with the same code (`observations.py`).
"""
