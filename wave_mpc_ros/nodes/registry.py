"""The package's executables: one place for what each node is and where it lives.

Standard library only: ``setup.py`` reads it (``runpy``) to declare the console
scripts, without importing the package or its dependencies.
"""

import signal

#: Asks a node process to write every thread's Python stack to its stderr (its log):
#: the bringup sends it before killing a node that does not stop.
STACKS_SIGNAL = signal.SIGUSR1

#: Longest wait for a node's DDS teardown (its entities, the context) at exit [s]; after
#: it the node's threads' stacks go to its stderr under :data:`TEARDOWN_TIMEOUT_LINE`
#: and it exits 1, its files closed. Below the bringup's stop timeout, with margin.
TEARDOWN_S = 6
#: The line faulthandler writes first when the teardown's wait ran out.
TEARDOWN_TIMEOUT_LINE = f"Timeout (0:00:{TEARDOWN_S:02d})!"

#: node executable -> (module whose ``main`` runs it, module of its Node class, class)
NODES: dict[str, tuple[str, str, str]] = {
    "wave_spectrum_node": ("wave_mpc_ros.nodes.wave_spectrum_node",
                           "wave_mpc_ros.nodes.wave_spectrum_node", "WaveSpectrumNode"),
    "plant_node": ("wave_mpc_ros.nodes.plant_node", "wave_mpc_ros.nodes.plant_node",
                   "PlantNode"),
    "mpc_node": ("wave_mpc_ros.nodes.mpc_node", "wave_mpc_ros.nodes.controller_node", "MPCNode"),
    "pd_node": ("wave_mpc_ros.nodes.pd_node", "wave_mpc_ros.nodes.controller_node", "PDNode"),
    "drift_node": ("wave_mpc_ros.nodes.drift_node", "wave_mpc_ros.nodes.controller_node",
                   "DriftNode"),
    "state_estimator_node": ("wave_mpc_ros.nodes.state_estimator_node",
                             "wave_mpc_ros.nodes.state_estimator_node", "StateEstimatorNode"),
    "buoy_node": ("wave_mpc_ros.nodes.buoy_node", "wave_mpc_ros.nodes.buoy_node", "BuoyNode"),
    "wave_predictor_node": ("wave_mpc_ros.nodes.wave_predictor_node",
                            "wave_mpc_ros.nodes.wave_predictor_node", "WavePredictorNode"),
    "recorder_node": ("wave_mpc_ros.nodes.recorder_node", "wave_mpc_ros.nodes.recorder_node",
                      "RecorderNode"),
}
#: The nodes that command the thrusters (a stack runs exactly one).
CONTROLLER_NODES = ("mpc_node", "pd_node", "drift_node")
#: Console scripts besides the nodes: name -> module with ``main``.
TOOLS = {"wave-mpc": "wave_mpc_ros.app.cli"}


def console_scripts() -> list[str]:
    """setup.py's entry points: every executable through ``wave_mpc_ros.app.entry``."""
    return [f"{name} = wave_mpc_ros.app.entry:{name.replace('-', '_')}"
            for name in (*TOOLS, *NODES)]
