"""Sensing: the simulated instruments, the state estimator, the buoy's wave predictor, the
vehicle's own sensing and wave-information noise.
"""
