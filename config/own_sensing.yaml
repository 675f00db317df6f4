# Scenario 'own_sensing': off the oracle with no buoy. The sea (Table II) is known
# only to the plant; wave_predictor_node (source: own) fits the waves' dynamic
# pressure the vehicle itself feels, from its pressure sensor and DVL, every second
# once its record covers the 400 s window, and publishes the forecast at the vehicle
# on wave/spectrum (method auto: the harmonic fit or the AR forecast, whichever
# forecast the last updates better). Until then it publishes a calm sea: the vehicle
# learns the sea on station for the first 400 s, then holds it on the forecast for
# 240 s. The estimator takes the dynamic pressure its sea may not explain as noise
# (Table II's own std at -15 m). ROS 2 params file, like config/mpc.yaml; metrics
# come from sim/ground_truth.
/**:
  ros__parameters:
    use_sim_time: true

/**/wave_spectrum_node:
  ros__parameters:
    format: auto
    sea_file: waves/table2.yaml
    publish_period_s: 1.0
    observed: false

/**/wave_predictor_node:
  ros__parameters:
    source: own
    method: auto
    window_s: 400.0
    min_period_s: 4.0
    max_period_s: 30.0
    direction_rad: 0.0
    frequencies: fitted
    components: 8
    depth_m: 50.0
    update_period_s: 1.0

/**/plant_node:
  ros__parameters:
    mode: lockstep
    dt_s: 0.2
    duration_s: 640.0
    start_time_s: 0.0
    physics: default
    integrator: rk4
    substeps: 4
    initial_x_m: 0.0
    initial_z_m: -15.0
    command_timeout_s: 30.0
    sensors: realistic
    sensor_seed: 1

/**/state_estimator_node:
  ros__parameters:
    sensors: realistic
    initial_x_m: 0.0
    initial_z_m: -15.0
    spectrum_wait_s: 120.0
    unmodelled_pressure_std_pa: 6840.0

/**/mpc_node:
  ros__parameters:
    rate_hz: 5.0
    target_x_m: 0.0
    target_z_m: -15.0
    controller: fast
    horizon_s: 6.0
    input_weight: 0.0001
    max_iterations: 10
    time_budget_s: 0.1
    rti: false
    substeps: 4
    spectrum_wait_s: 120.0

/**/recorder_node:
  ros__parameters:
    output_dir: bags
    flush_period_s: 1.0
