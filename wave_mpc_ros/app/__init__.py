"""The application: the command line, the bringup and its run plan, offline re-runs,
progress, entry points.
"""
