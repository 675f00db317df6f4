"""Console-script entry points: fix the BLAS thread count before numpy loads.

numpy's BLAS (OpenBLAS here) reads its thread count once, when numpy is first
imported, and by default starts a thread per core. Our solves are small dense
operations where those threads only contend with the other nodes' processes
and with each other (issue #11 reports a 10 s horizon at 15–35 ms per step
median with default threads on a loaded 2-core machine, 3–14 ms with one;
``benchmarks/blas_threads.py`` measures it side by side). So every
entry point sets one thread per process unless the user chose otherwise
(``OPENBLAS_NUM_THREADS``/``OMP_NUM_THREADS``/``MKL_NUM_THREADS`` already set,
or ``WAVE_MPC_BLAS_THREADS=N``), and only then imports the real module.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys


def _interrupted_while_loading(_signum: int, _frame: object) -> None:
    # Ctrl-C while the modules load (numpy, numba, rclpy: most of a second) ends as
    # every interrupt does: one line and 130, not a traceback of an import.
    os.write(2, f"{os.path.basename(sys.argv[0])}: interrupted\n".encode())
    os._exit(130)


_LOADING = signal.getsignal(signal.SIGINT) is not signal.SIG_IGN  # an ignored one stays so
if _LOADING:
    signal.signal(signal.SIGINT, _interrupted_while_loading)

from ..nodes.registry import NODES, TOOLS  # noqa: E402 - after the handler

BLAS_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def blas_environment(env: dict[str, str] | None = None) -> dict[str, str]:
    """``env`` (default: ``os.environ``) with the BLAS thread variables defaulted."""
    env = os.environ if env is None else env
    threads = env.get("WAVE_MPC_BLAS_THREADS", "1")
    for var in BLAS_VARIABLES:
        env.setdefault(var, threads)
    return env  # type: ignore[return-value]


def _run(module: str) -> int | None:
    """Import ``module`` with the BLAS default set, run its ``main``, pass on its exit code."""
    blas_environment()
    main = importlib.import_module(module).main
    if _LOADING:  # loaded: Ctrl-C is a KeyboardInterrupt again, which main handles
        signal.signal(signal.SIGINT, signal.default_int_handler)
    return main()


def _entry(module: str):
    def run() -> int | None:
        return _run(module)

    run.__doc__ = f"Run {module} (one BLAS thread unless chosen otherwise)."
    return run


# One callable per executable of the registry (setup.py names them wave_mpc_ros.app.entry:<name>).
wave_mpc = _entry(TOOLS["wave-mpc"])
for _name, (_module, _, _) in NODES.items():
    globals()[_name] = _entry(_module)
