# Scenario 'pd_sensors': the tuned PD on Table II off the oracle: the plant publishes
# realistic sensors (DVL, pressure, IMU, USBL; core.sensors, README "Sensors") and
# its exact state only on sim/ground_truth; state_estimator_node fuses the sensors
# into odom, which the controller reads. ROS 2 params file, like config/mpc.yaml;
# metrics come from sim/ground_truth.
/**:
  ros__parameters:
    use_sim_time: true
/**/wave_spectrum_node:
  ros__parameters:
    format: auto
    sea_file: waves/table2.yaml
    publish_period_s: 1.0
/**/plant_node:
  ros__parameters:
    mode: lockstep
    dt_s: 0.2
    duration_s: 240.0
    physics: default
    integrator: rk4
    substeps: 4
    initial_x_m: 0.0
    initial_z_m: -15.0
    command_timeout_s: 30.0
    sensors: realistic
    sensor_seed: 1
/**/pd_node:
  ros__parameters:
    rate_hz: 5.0
    target_x_m: 0.0
    target_z_m: -15.0
    kp_x: 6.07222
    kp_z: 23.530421
    kd_x: 3.241244
    kd_z: 24.464766
    derivative: difference
/**/state_estimator_node:
  ros__parameters:
    sensors: realistic
    initial_x_m: 0.0
    initial_z_m: -15.0
    accel_noise_psd: 0.002
    disturbance_walk_psd: 1.0
    history_s: 2.0
/**/recorder_node:
  ros__parameters:
    output_dir: bags
    flush_period_s: 1.0
