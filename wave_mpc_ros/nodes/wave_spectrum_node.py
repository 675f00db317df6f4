"""wave_spectrum_node: publish the sea (T, H, phi, direction) the controllers plan with.

Publishes the observed spectrum on ``wave/spectrum`` and, for simulation, the
true one on ``wave/spectrum/truth`` (the plant's sea), both latched. With
observation noise enabled every publish of ``wave/spectrum`` draws fresh
Gaussian noise on H, T and phi (seeded), while the truth stays exact.
Republishes on every parameter change and every ``publish_period_s`` of the
node clock (sim time under ``use_sim_time``).
"""

from __future__ import annotations

import numpy as np
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray

from ..core.errors import InputError
from ..core.seastate_io import load_sea_yaml
from ..core.waves import SeaState
from . import interfaces as itf
from .params import accept, declare_choice, declare_float, declare_int, declare_string, reject
from .runtime import StackNode, main_for, resolve_file

SOURCES = ("yaml",)


def noisy_observation(sea: SeaState, rng: np.random.Generator, sigma_height_m: float,
                      sigma_period_s: float, sigma_phase_rad: float) -> SeaState:
    """The sea with additive Gaussian noise on H, T, phi (H clipped >= 0, T to >= 0.1 s)."""
    n = sea.n_components
    height = np.maximum(sea.height_m + sigma_height_m * rng.standard_normal(n), 0.0)
    period = np.maximum(sea.period_s + sigma_period_s * rng.standard_normal(n), 0.1)
    phase = sea.phase_rad + sigma_phase_rad * rng.standard_normal(n)
    return sea.with_(height_m=height, period_s=period, phase_rad=phase)


class WaveSpectrumNode(StackNode):
    def __init__(self) -> None:
        super().__init__("wave_spectrum_node")
        self.source = declare_choice(self, "source", "yaml", SOURCES,
                                     "where the sea comes from")
        self.sea_file = declare_string(self, "sea_file", "waves/table2.yaml",
                                       "sea-state YAML (absolute, relative, or shipped config)",
                                       read_only=False)
        self.period = declare_float(self, "publish_period_s", 1.0, 0.01, 3600.0,
                                    "republish period of the node clock [s]", read_only=True)
        self.sigma_h = declare_float(self, "noise_height_m", 0.0, 0.0, 10.0,
                                     "std of the observation noise on H [m]", read_only=False)
        self.sigma_t = declare_float(self, "noise_period_s", 0.0, 0.0, 10.0,
                                     "std of the observation noise on T [s]", read_only=False)
        self.sigma_p = declare_float(self, "noise_phase_rad", 0.0, 0.0, 10.0,
                                     "std of the observation noise on phi [rad]",
                                     read_only=False)
        seed = declare_int(self, "noise_seed", 0, 0, 2**31 - 1, "seed of the noise generator")
        self.rng = np.random.default_rng(seed)
        self.sea = self._load(self.sea_file)
        self.pub = self.create_publisher(Float64MultiArray, itf.TOPIC_SPECTRUM, itf.QOS_LATCHED)
        self.pub_truth = self.create_publisher(Float64MultiArray, itf.TOPIC_SPECTRUM_TRUTH,
                                               itf.QOS_LATCHED)
        self.add_on_set_parameters_callback(self._on_set)
        self.publish_sea()
        self.create_timer(self.period, self.publish_sea)
        self.get_logger().info(
            f"sea '{self.sea.name}' from {self.sea.source}: {self.sea.n_components} components, "
            f"Hs {self.sea.significant_height_m:.2f} m, depth {self.sea.depth_m:g} m")

    def _load(self, value: str) -> SeaState:
        return load_sea_yaml(resolve_file(value, "waves"))

    @property
    def noisy(self) -> bool:
        return self.sigma_h > 0 or self.sigma_t > 0 or self.sigma_p > 0

    def publish_sea(self) -> None:
        self.pub_truth.publish(itf.spectrum_to_msg(self.sea))
        observed = (noisy_observation(self.sea, self.rng, self.sigma_h, self.sigma_t,
                                      self.sigma_p) if self.noisy else self.sea)
        self.pub.publish(itf.spectrum_to_msg(observed))

    def _on_set(self, params: list[Parameter]) -> object:
        changes = {p.name: p.value for p in params}
        if "sea_file" in changes:
            try:
                sea = self._load(str(changes["sea_file"]))
            except InputError as exc:
                return reject(str(exc))
            self.sea = sea
        self.sigma_h = float(changes.get("noise_height_m", self.sigma_h))
        self.sigma_t = float(changes.get("noise_period_s", self.sigma_t))
        self.sigma_p = float(changes.get("noise_phase_rad", self.sigma_p))
        self.publish_sea()
        return accept()


main = main_for(WaveSpectrumNode)

if __name__ == "__main__":
    main()
