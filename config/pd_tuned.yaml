# Scenario 'pd_tuned': the PD baseline with the best-tuned gains, found by
# `wave-mpc tune-pd --seed 2026` (199 closed-loop runs of
# 240 s, Nelder-Mead on log-gains, paper form: de = change of error per step)
# on a sea that is NOT the test sea: JONSWAP Hs 4.5 m Tp 10 s gamma 3.3 (seed 2026),
# 48 components, depth 50 m; standard RMS there
# 0.0387 m. ROS 2 params file, like config/pd.yaml.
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
    kp_x: 6.07222
    kp_z: 23.530421
    kd_x: 3.241244
    kd_z: 24.464766
    derivative: difference
/**/recorder_node:
  ros__parameters:
    output_dir: bags
    flush_period_s: 1.0
