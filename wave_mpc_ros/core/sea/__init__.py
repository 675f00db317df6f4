"""The sea: Linear Wave Theory, spectra, buoy records and their decomposition, the limits
of real seas.
"""
