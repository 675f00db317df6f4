"""mpc_node: see :mod:`wave_mpc_ros.nodes.controller_node`."""

from .controller_node import MPCNode
from .runtime import main_for

main = main_for(MPCNode)

if __name__ == "__main__":
    main()
