# Scenario 'mpc_3d': our 6-DOF MPC (6 s horizon) on the vLBV300 in six degrees of
# freedom, Table II's sea turned 45 deg off the heading (x), so the waves push it in
# surge, sway, heave and yaw. The station is the pose (0, 0, -15 m, heading 0); the
# controller's model is the plant's (wave-mpc bringup and the launch file pass it on).
# ROS 2 params file, like config/mpc.yaml.
/**:
  ros__parameters:
    use_sim_time: true

/**/wave_spectrum_node:
  ros__parameters:
    format: auto
    sea_file: waves/table2.yaml
    wave_direction_deg: 45.0
    publish_period_s: 1.0

/**/plant_node:
  ros__parameters:
    model: 3d
    mode: lockstep
    dt_s: 0.2
    duration_s: 240.0
    substeps: 4
    initial_x_m: 0.0
    initial_y_m: 0.0
    initial_z_m: -15.0
    initial_yaw_rad: 0.0
    command_timeout_s: 30.0

/**/mpc_node:
  ros__parameters:
    model: 3d
    rate_hz: 5.0
    target_x_m: 0.0
    target_y_m: 0.0
    target_z_m: -15.0
    target_yaw_rad: 0.0
    controller: fast
    horizon_s: 6.0
    input_weight: 0.0001
    heading_weight: 1.0
    max_iterations: 2
    time_budget_s: 0.1
    rti: false
    substeps: 4

/**/recorder_node:
  ros__parameters:
    output_dir: bags
    flush_period_s: 1.0
