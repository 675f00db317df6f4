"""drift_node: see :mod:`wave_mpc_ros.nodes.controller_node`."""

from .controller_node import DriftNode
from .runtime import main_for

main = main_for(DriftNode)

if __name__ == "__main__":
    main()
