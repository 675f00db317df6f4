# The vLBV300 in six degrees of freedom: the values beyond Table I (sources and
# assumptions: doc/reference/vehicle.md). Edit a copy for your vehicle and pass it
# with `wave-mpc simulate --vehicle FILE`; keys left out keep these values.
area_y_m2: 0.273
drag_coeff_y: 1.06
added_mass_y_kg: 36.7
inertia_yy_kg_m2: 1.60
added_inertia_kg_m2: [0.84, 1.50, 1.50]
rot_drag_quadratic: [0.30, 1.63, 1.63]
rot_drag_linear: [0.20, 0.20, 0.20]
cb_above_cg_m: 0.03
munk_moments: false
thrusters:
  positions_m:   # u1..u6, body frame from the CG [m]
    - [0.25, -0.15, 0.0]
    - [0.25, 0.15, 0.0]
    - [-0.25, -0.15, 0.0]
    - [-0.25, 0.15, 0.0]
    - [0.0, -0.17, 0.0]
    - [0.0, 0.17, 0.0]
