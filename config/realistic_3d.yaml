# Scenario 'realistic_3d': the whole chain off the oracle in six degrees of freedom.
# Table II turned 45 deg off the heading is known only to the plant and to a simulated
# Spotter buoy 100 m up-wave (along the waves' 45 deg); wave_predictor_node fits the
# buoy's record with its directional fit, the sway included, and publishes the sea at
# the vehicle; the plant publishes the 6-DOF instruments, state_estimator_node makes
# odom, our 6-DOF MPC holds station from both. A real sea has a current and real
# thrusters lag: the plant has 0.2 m/s towards 45 deg (along the waves), which no node
# is told, and realistic thrusters, which the MPC knows. The run starts at t = 400 s, so the
# buoy's record before it fills the first window. ROS 2 params file, like
# config/mpc.yaml; metrics come from sim/ground_truth.
/**:
  ros__parameters:
    use_sim_time: true

/**/wave_spectrum_node:
  ros__parameters:
    format: auto
    sea_file: waves/table2.yaml
    wave_direction_deg: 45.0
    publish_period_s: 1.0
    observed: false

/**/buoy_node:
  ros__parameters:
    x_m: -70.710678
    y_m: -70.710678
    rate_hz: 2.5
    noise_std_m: 0.01
    seed: 5
    history_s: 400.0

/**/wave_predictor_node:
  ros__parameters:
    window_s: 400.0
    min_period_s: 4.0
    max_period_s: 30.0
    frequencies: fitted
    components: 8
    directional: true
    sway: true
    depth_m: 50.0
    update_period_s: 1.0

/**/plant_node:
  ros__parameters:
    model: 3d
    mode: lockstep
    dt_s: 0.2
    duration_s: 240.0
    start_time_s: 400.0
    substeps: 4
    initial_x_m: 0.0
    initial_y_m: 0.0
    initial_z_m: -15.0
    initial_yaw_rad: 0.0
    command_timeout_s: 30.0
    sensors: realistic
    sensor_seed: 1
    current_speed_mps: 0.2
    current_towards_rad: 0.785398
    thrusters: realistic

/**/state_estimator_node:
  ros__parameters:
    model: 3d
    thrusters: realistic
    sensors: realistic
    initial_x_m: 0.0
    initial_y_m: 0.0
    initial_z_m: -15.0
    initial_yaw_rad: 0.0
    spectrum_wait_s: 120.0
    # the waves the predicted sea leaves out, measured over the last minute from the
    # pressure and DVL records (as in config/realistic.yaml)
    unmodelled_pressure_std_pa: 0.0
    unmodelled_pressure_window_s: 60.0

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
    spectrum_wait_s: 120.0
    thrusters: realistic
    # the odometry is the estimator's: its velocity error is the disturbance estimate's
    # noise, and a weight on command changes keeps that noise out of the thrusters
    disturbance_velocity_std_mps: 0.05
    command_change_weight: 0.1

/**/recorder_node:
  ros__parameters:
    output_dir: bags
    flush_period_s: 1.0
