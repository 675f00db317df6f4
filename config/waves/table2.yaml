# Table II of the paper "Model Predictive Control for Underwater Robots in
# Ocean Waves": the wave field of all its simulations (50 m water depth, NETS
# off Newport, OR). Our copy of the paper lacks the table; these values were
# recovered from the paper's original code and saved runs (dan-fern/WavesMPC,
# see the project's data README). Directions are 0 (2-D surge/heave analysis).
name: table2
depth_m: 50.0
reference_time_s: 0.0
components:
  - {period_s: 10.0, height_m: 1.8, phase_rad: -pi/2}
  - {period_s: 8.0,  height_m: 0.9, phase_rad: -pi/4}
  - {period_s: 12.0, height_m: 1.6, phase_rad: -5*pi/8}
  - {period_s: 11.0, height_m: 1.3, phase_rad: 4*pi/13}
  - {period_s: 6.0,  height_m: 0.4, phase_rad: -pi/15}
  - {period_s: 7.0,  height_m: 0.5, phase_rad: pi/3}
  - {period_s: 9.0,  height_m: 1.1, phase_rad: -pi/18}
  - {period_s: 25.0, height_m: 0.7, phase_rad: -7*pi/4}
