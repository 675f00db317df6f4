"""wave_spectrum_node: publish the sea (T, H, phi, direction) the controllers plan with.

The sea comes from any source the core reads (``sea_file``: a sea YAML, a CDIP
NetCDF/CSV or Spotter record decomposed by DFT, an NDBC spectral or standard
meteorological file, or a parametric spec such as ``jonswap:hs=4.5,tp=10,depth=50``),
through :func:`core.sources.load_sea`.

Publishes the observed spectrum on ``wave/spectrum`` and, for simulation, the
true one on ``wave/spectrum/truth`` (the plant's sea), both latched. With
observation noise enabled every publish of ``wave/spectrum`` draws fresh
Gaussian noise on H, T and phi (seeded), while the truth stays exact. With
``observed: false`` only the truth is published (the forecast then comes from
``wave_predictor_node``, which fits it from a buoy).
Republishes on every parameter change and every ``publish_period_s`` of the
node clock (sim time under ``use_sim_time``).
"""

from __future__ import annotations

import math

import numpy as np
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray

from ..core.errors import InputError
from ..core.sea.buoy import parse_time
from ..core.sea.decompose import DEFAULT_COMPONENTS
from ..core.sea.sources import FORMATS, SeaSource, load_sea
from ..core.sea.waves import SeaState
from ..core.sensing.noise import perturb
from . import interfaces as itf
from .params import (
    accept,
    declare_bool,
    declare_choice,
    declare_float,
    declare_int,
    declare_string,
    reject,
)
from .runtime import StackNode, main_for, resolve_file


class WaveSpectrumNode(StackNode):
    def __init__(self) -> None:
        super().__init__("wave_spectrum_node")
        self.format = declare_choice(self, "format", "auto", FORMATS,
                                     "format of sea_file (auto: from its name and content)")
        self.sea_file = declare_string(self, "sea_file", "waves/table2.yaml",
                                       "sea YAML, buoy file or jonswap:... spec (absolute, "
                                       "relative, or shipped config)", read_only=False)
        self.record_time = declare_string(self, "record_time", "",
                                          "UTC time of the record / window start ('' = newest"
                                          " record, longest clean run)")
        self.components = declare_int(self, "components", DEFAULT_COMPONENTS, 0, 100_000,
                                      "DFT components kept from a time series (0 = all)")
        self.depth_override = declare_float(self, "depth_m", 0.0, 0.0, 12_000.0,
                                            "water depth [m] where the file lacks it (0 = file)")
        self.phase_seed = declare_int(self, "phase_seed", 0, 0, 2**31 - 1,
                                      "random phases of spectral sources (NDBC gives none)")
        self.window_s = declare_float(self, "window_s", 1200.0, 10.0, 1e6,
                                      "analysed window of a time series [s]")
        self.directions = declare_int(self, "directions", 1, 1, 360,
                                      "directional NDBC spectra: directions per band (a "
                                      "short-crested sea; 1 = each band's mean direction)")
        self.turn_deg = declare_float(self, "wave_direction_deg", 0.0, -360.0, 360.0,
                                      "turn every component's direction by this, from x "
                                      "towards y [deg] (the CLI's --wave-direction: waves "
                                      "off the heading, for a 3-D plant)", read_only=True)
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
        self.observed = declare_bool(self, "observed", True,
                                     "publish wave/spectrum too (false: only the truth, when "
                                     "wave_predictor_node gives the forecast)")
        self.rng = np.random.default_rng(seed)
        self.sea = self._load(self.sea_file)
        self.pub = (self.create_publisher(Float64MultiArray, itf.TOPIC_SPECTRUM, itf.QOS_LATCHED)
                    if self.observed else None)
        self.pub_truth = self.create_publisher(Float64MultiArray, itf.TOPIC_SPECTRUM_TRUTH,
                                               itf.QOS_LATCHED)
        self.add_on_set_parameters_callback(self._on_set)
        self.publish_sea()
        self.create_timer(self.period, self.publish_sea)
        self.get_logger().info(
            f"sea '{self.sea.name}' from {self.sea.source}: {self.sea.n_components} components, "
            f"Hs {self.sea.significant_height_m:.2f} m, depth {self.sea.depth_m:g} m")

    def _load(self, value: str) -> SeaState:
        spec = value if value.split(":", 1)[0].lower() in ("jonswap", "pm") \
            else str(resolve_file(value, "waves"))
        src = SeaSource(spec, format=self.format,
                        time=parse_time(self.record_time, "record_time") if self.record_time
                        else None,
                        components=self.components or None,
                        depth_m=self.depth_override or None, seed=self.phase_seed,
                        window_s=self.window_s, directions=self.directions)
        sea, report = load_sea(src)
        for line in report.lines:
            self.get_logger().info(line)
        if self.turn_deg:
            sea = sea.with_(direction_rad=sea.direction_rad + math.radians(self.turn_deg))
            self.get_logger().info(f"every direction turned {self.turn_deg:g} deg")
        return sea

    @property
    def noisy(self) -> bool:
        return self.sigma_h > 0 or self.sigma_t > 0 or self.sigma_p > 0

    def publish_sea(self) -> None:
        self.pub_truth.publish(itf.spectrum_to_msg(self.sea))
        if self.pub is None:
            return
        observed = (perturb(self.sea, self.rng, self.sigma_h, self.sigma_t, self.sigma_p)
                    if self.noisy else self.sea)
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
