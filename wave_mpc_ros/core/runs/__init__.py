"""Runs: the closed loop (oracle and off it), scenarios by name, metrics, the paper's fixed
facts.
"""
