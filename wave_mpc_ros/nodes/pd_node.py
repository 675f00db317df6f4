"""pd_node: see :mod:`wave_mpc_ros.nodes.controller_node`."""

from .controller_node import PDNode
from .runtime import main_for

main = main_for(PDNode)

if __name__ == "__main__":
    main()
