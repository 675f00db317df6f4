"""The vehicle: the vLBV300's model, the plants that integrate it, the integrators and the
kernels the plant and the MPC share.
"""
