# Scenario 'pd': the PD baseline (the paper's gains) on Table II, corrected physics.
# ROS 2 params-file format: used by launch/station_keeping.launch.py and by
# 'wave-mpc bringup --scenario pd'. Every parameter with its description
# and range: 'wave-mpc describe NODE' (or 'ros2 param describe' in a full ROS install).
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

/**/pd_node:
  ros__parameters:
    rate_hz: 5.0
    target_x_m: 0.0
    target_z_m: -15.0
    kp_x: 1.4
    kp_z: 1.8
    kd_x: 2.7
    kd_z: 3.2
    derivative: difference

/**/recorder_node:
  ros__parameters:
    output_dir: bags
    flush_period_s: 1.0
