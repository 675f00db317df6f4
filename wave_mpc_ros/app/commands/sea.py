"""``wave-mpc sea``: a sea from a buoy file or a parametric spectrum, described."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .common import (
    _sea_source,
)


def cmd_sea(args: argparse.Namespace) -> int:
    """Build a sea from a buoy file or a parametric spectrum and describe it."""
    from ...core.sea.sources import load_sea
    from ...core.sea.waves import WaveField

    sea, report = load_sea(_sea_source(args, args.source))
    field = WaveField(sea)
    order = np.argsort(-sea.height_m, kind="stable")
    shown = order[: args.show]
    lines = [f"Sea: {sea.name}", f"format: {report.format}; depth {sea.depth_m:g} m", *(
        f"  {line}" for line in report.lines), "",
        f"{'#':>4} {'T [s]':>8} {'H [m]':>8} {'phi [rad]':>10} {'dir [deg]':>9} {'L [m]':>8}"]
    for rank, i in enumerate(shown, start=1):
        lines.append(f"{rank:>4} {sea.period_s[i]:>8.3f} {sea.height_m[i]:>8.4f} "
                     f"{sea.phase_rad[i]:>10.4f} {np.degrees(sea.direction_rad[i]):>9.1f} "
                     f"{field.wavelength_m[i]:>8.1f}")
    if sea.n_components > len(shown):
        lines.append(f"  ... {sea.n_components - len(shown)} more (--show N)")
    lines.append("")
    hs = sea.significant_height_m
    if report.hs_source_m:
        what = "4 std of the window" if report.decomposition else "the source"
        lines.append(f"Hs: components {hs:.3f} m, {what} {report.hs_source_m:.3f} m "
                     f"({100 * (hs / report.hs_source_m - 1):+.1f} %)")
    else:
        lines.append(f"Hs: components {hs:.3f} m")
    lines.append(f"Tp (most energetic component): {sea.peak_period_s:.2f} s")
    d = report.decomposition
    if d is not None:
        ex = d.explained()
        marks = [n for n in (8, 16, 32, 64, 128, 256, 512) if n <= ex.size]
        lines.append("explained variance: " + ", ".join(
            f"N={n} {100 * ex[n - 1]:.1f} %" for n in marks))
    print("\n".join(lines))
    if args.out is not None:
        from ...core.sea.seastate_io import dump_sea_yaml

        dump_sea_yaml(sea, args.out)
        print(f"sea written: {args.out}")
    if args.plots is not None:
        from ...studies.plots import explained_variance, sea_profile

        stem = Path(str(args.source).split(":")[0]).stem or "sea"
        rec_t = rec_eta = None
        if d is not None:
            w = d.window
            x = np.arange(w.eta_m.size)
            rec_t = w.t_s - w.t_s[0]
            rec_eta = w.eta_m - np.polyval(np.polyfit(x, w.eta_m, 1), x)
        paths = [sea_profile(sea, args.plots / f"{stem}_fig3_profile.png", record_t=rec_t,
                             record_eta=rec_eta)]
        if d is not None:
            paths.append(explained_variance(d.explained(), sea.n_components,
                                            args.plots / f"{stem}_explained_variance.png",
                                            title=f"{Path(args.source).name}: window of "
                                                  f"{d.window.t_s[-1] - d.window.t_s[0]:.0f} s"))
        print(f"plots: {', '.join(str(p) for p in paths)}")
    return 0
