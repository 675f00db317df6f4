# Scenario 'pd_tuned_3d': the 3-D PD baseline with its tuned gains
# (core.control.tuning.TUNED_PD3D_KP/KD: `wave-mpc tune-pd --model 3d`, on a sea that
# is not this one) on the sea and vehicle of 'mpc_3d' (Table II turned 45 deg, six
# degrees of freedom). ROS 2 params file, like config/mpc.yaml.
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

/**/pd_node:
  ros__parameters:
    model: 3d
    rate_hz: 5.0
    target_x_m: 0.0
    target_y_m: 0.0
    target_z_m: -15.0
    target_yaw_rad: 0.0
    kp_x: 6.07222
    kp_y: 13.79715
    kp_z: 23.530421
    kp_yaw: 0.129821
    kd_x: 3.241244
    kd_y: 7.709753
    kd_z: 24.464766
    kd_yaw: 5.241163
    derivative: difference

/**/recorder_node:
  ros__parameters:
    output_dir: bags
    flush_period_s: 1.0
