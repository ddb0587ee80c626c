"""The retarget node (service and clip playback)."""
