# The viewer's page (bob_viewer.config.ViewerConfig): how it looks and what its forms start with.
# A node parameter `config` names another file of these keys; unknown keys are refused.
rate_hz: 30.0                       # at most this many frames a second go to the page (the app's rate)
events: 8                           # the last events shown in the page
camera_position: [3.2, -3.2, 1.9]   # m, world frame (Z up); the page's starting view and "reset view"
camera_look_at: [0.0, 0.0, 0.9]
camera_fov_deg: 50.0                # vertical field of view
floor_size: 20.0                    # m, the grid drawn on the floor
ghost_rgb: [242, 217, 77]           # the reference ghost (frames under `reference/`), as in `./bob view`
ghost_opacity: 0.3
strike_height: 1.2                  # m: a strike target placed by clicking the floor floats this high
strike_radius: 0.2                  # m
navigate_radius: 0.3                # m
goal_timeout: 5.0                   # s of simulated time; 0: none
