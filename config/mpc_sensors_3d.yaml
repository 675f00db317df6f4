# Scenario 'mpc_sensors_3d': 'mpc_3d' (our 6-DOF MPC, the vLBV300 in six degrees of
# freedom, Table II turned 45 deg) off the oracle state: the plant publishes the
# 6-DOF instruments (3-axis DVL, pressure, IMU with its AHRS, USBL x, y, z;
# core.sensing.sensors3d) and its exact state only on sim/ground_truth;
# state_estimator_node fuses them into odom, which the controller reads. The sea is
# still the true one. ROS 2 params file, like config/mpc.yaml.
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
    sensors: realistic
    sensor_seed: 1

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

/**/state_estimator_node:
  ros__parameters:
    model: 3d
    sensors: realistic
    initial_x_m: 0.0
    initial_y_m: 0.0
    initial_z_m: -15.0
    initial_yaw_rad: 0.0
    accel_noise_psd: 0.002
    disturbance_walk_psd: 1.0
    history_s: 2.0

/**/recorder_node:
  ros__parameters:
    output_dir: bags
    flush_period_s: 1.0
