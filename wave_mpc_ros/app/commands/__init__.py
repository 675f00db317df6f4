"""The ``wave-mpc`` commands by group; :mod:`wave_mpc_ros.app.cli` parses the command
line and calls them."""
