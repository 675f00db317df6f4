"""One entry point for every sea source: a file (any supported format) or a parametric spec.

``load_sea(SeaSource(...))`` returns the :class:`SeaState` and a report (what was
read, which window or record, Hs / Tp checks, explained variance). Used by the
``wave-mpc sea`` command, the simulators and the spectrum node alike.

Parametric seas are written ``jonswap:hs=4.5,tp=10,gamma=3.3,depth=50,n=48,seed=1``
or ``pm:hs=4.5,tp=10,depth=50`` (Pierson-Moskowitz).
"""

from __future__ import annotations

import functools
import gzip
import math
from dataclasses import dataclass, field, replace
from datetime import datetime
from pathlib import Path
from typing import Literal

import numpy as np

from ..errors import InputError
from ..inputs import regular_file
from .buoy import (
    ElevationRecord,
    attach_directions,
    check_elevations,
    kept_bands,
    parse_time,
    pick_record,
    read_cdip_csv,
    read_cdip_netcdf,
    read_elevation_csv,
    read_ndbc_spectrum,
    read_ndbc_stdmet,
    read_spotter_flt,
    spectral_sea,
    stdmet_sea,
)
from .decompose import DEFAULT_COMPONENTS, DEFAULT_WINDOW_S, Decomposition, decompose
from .limits import (
    MAX_COMPONENTS,
    MAX_ELEVATION_M,
    PERIOD_RANGE_S,
    check_components,
    check_depth,
    check_hs,
    check_period,
)
from .seastate_io import load_sea_yaml
from .spectra import jonswap, pierson_moskowitz, random_phase_sea, short_crested
from .waves import SeaState

#: How far a parametric sea's Hs may fall from the asked one (discretisation) [-].
HS_RESOLUTION = 0.1
FORMATS = ("auto", "yaml", "cdip-nc", "cdip-csv", "spotter", "csv", "ndbc-spec", "ndbc-stdmet",
           "parametric")


@dataclass
class SeaSource:
    """Where a sea comes from and how to make it.

    ``time``: record to pick (spectra, stdmet) or window start (time series),
    UTC; default newest record / start of the longest clean run.
    ``components``: how many DFT components to keep (time series); ``None``
    keeps all. ``depth_m``: water depth where the file does not give it.
    ``seed``: random phases for spectra (NDBC gives no phases).
    ``directions``: a directional NDBC spectrum's bands spread over this many
    directions each (a short-crested sea, :func:`spectra.short_crested`); 1 keeps
    each band's mean direction.
    """

    spec: str
    format: str = "auto"
    time: datetime | None = None
    components: int | None = DEFAULT_COMPONENTS
    depth_m: float | None = None
    seed: int = 0
    window_s: float | None = DEFAULT_WINDOW_S
    gap_policy: Literal["longest", "interpolate"] = "interpolate"
    max_gap_s: float = 5.0
    resample: bool = False
    preserve_energy: bool = False
    x_heading_deg: float | None = None
    directions: int = 1


@dataclass
class SeaReport:
    """What :func:`load_sea` did, for people: lines of text and the key checks."""

    format: str
    lines: list[str] = field(default_factory=list)
    hs_source_m: float | None = None
    decomposition: Decomposition | None = None


def _first_line(path: Path) -> str:
    """The first non-empty line (through gzip, a BOM dropped), '' for an empty file; at
    most the first 64 kB are looked at. ``path`` is a checked regular file."""
    try:
        with path.open("rb") as fh:
            magic = fh.read(2)
        opener = gzip.open if magic == b"\x1f\x8b" else open
        with opener(path, "rb") as fh:  # type: ignore[operator]
            head = fh.read(1 << 16)
    except (OSError, EOFError):
        raise InputError("cannot read the file", source=path) from None
    text = head.decode("utf-8", errors="replace").lstrip("\ufeff")
    return next((line for line in text.splitlines() if line.strip()), "")


def detect_format(path: Path) -> str:
    """The format from the name, else from the first line (content beats a bad name)."""
    regular_file(path)
    name = path.name.lower().removesuffix(".gz")
    head = _first_line(path)
    if not head.strip() and path.stat().st_size == 0:
        raise InputError("empty file", source=path)
    if "outz(mm)" in head.lower() and "gps_epoch_time" in head.lower():
        return "spotter"
    if "significantwaveheight" in head.replace("_", "").lower():
        raise InputError("a Spotter bulk-parameter (summary) file, not a displacement record: "
                         "give the *_FLT.csv displacement file", source=path)
    if name.endswith((".yaml", ".yml")):
        return "yaml"
    if name.endswith((".nc", ".nc4", ".h5")):
        return "cdip-nc"
    if name.endswith("_flt.csv"):
        return "spotter"
    if name.endswith(".csv"):
        return "cdip-csv" if "time_utc" in head and "z_m" in head else "csv"
    if name.endswith((".data_spec", ".swden")) or "swden" in name:
        return "ndbc-spec"
    if name.endswith(".txt"):
        if "WVHT" in head:
            return "ndbc-stdmet"
        tokens = head.split()
        if tokens and "." in tokens[5 if len(tokens) > 5 else -1]:
            return "ndbc-spec"
    raise InputError("cannot tell the format from the name; give it explicitly "
                     f"(one of {', '.join(FORMATS[1:])})", source=path, field="format")


#: The formats that are a displacement (heave) time series, and their readers.
ELEVATION_READERS = {"cdip-nc": read_cdip_netcdf, "cdip-csv": read_cdip_csv,
                     "spotter": read_spotter_flt, "csv": read_elevation_csv}


def read_elevation(path: str | Path, fmt: str = "auto") -> ElevationRecord:
    """A buoy's heave record (CDIP NetCDF or CSV, Spotter ``*_FLT.csv``, plain CSV),
    checked (:func:`buoy.check_elevations`); a spectral or sea file is refused."""
    p = regular_file(path)
    fmt = detect_format(p) if fmt == "auto" else fmt
    if fmt not in ELEVATION_READERS:
        raise InputError(f"a {fmt} file is not a displacement record (give one of: CDIP "
                         "NetCDF or CSV, a Spotter *_FLT.csv, a time,elevation CSV)",
                         source=p)
    rec = ELEVATION_READERS[fmt](p)
    check_elevations(rec)
    return rec


def parse_parametric(spec: str) -> SeaState:
    """``jonswap:hs=..,tp=..[,gamma=3.3,depth=50,n=48,seed=0,fmin=..,fmax=..]`` or ``pm:...``."""
    kind, _, rest = spec.partition(":")
    kind = kind.strip().lower()
    if kind not in ("jonswap", "pm"):
        raise InputError(f"unknown parametric spectrum {kind!r} (jonswap or pm)", field="sea")
    values: dict[str, float] = {}
    allowed = {"hs", "tp", "gamma", "depth", "n", "seed", "fmin", "fmax"}
    for item in filter(None, (s.strip() for s in rest.split(","))):
        key, sep, val = item.partition("=")
        if not sep:
            raise InputError(f"expected key=value, got {item!r}", field="sea")
        if key.strip().lower() not in allowed:
            raise InputError(f"unknown key {key.strip()!r} (one of {', '.join(sorted(allowed))})",
                             field="sea")
        name = key.strip().lower()
        if name in values:
            raise InputError(f"{name} is given twice", field="sea")
        try:
            values[name] = float(val)
        except ValueError:
            raise InputError(f"{key}: not a number: {val!r}", field="sea") from None
        if not math.isfinite(values[name]):
            raise InputError(f"{name} must be a finite number, got {val.strip()!r}",
                             field="sea")
    for key in ("hs", "tp", "depth"):
        if key not in values:
            raise InputError(f"{kind} needs {key}=", field="sea")
        if not (math.isfinite(values[key]) and values[key] > 0):
            raise InputError(f"{key} must be > 0", field="sea")
    hs, tp, depth = values["hs"], values["tp"], values["depth"]
    check_hs(hs, field="sea: hs")
    check_period(tp, field="sea: tp")
    check_depth(depth, field="sea: depth")
    gamma = values.get("gamma", 3.3)
    if not (math.isfinite(gamma) and 1.0 <= gamma <= 20.0):
        raise InputError(f"gamma {gamma:g} is outside 1-20", field="sea")
    n_given = values.get("n", 48.0)
    if n_given != int(n_given) or not 2 <= n_given <= MAX_COMPONENTS:
        raise InputError(f"n (components) must be a whole number 2 to {MAX_COMPONENTS}, got "
                         f"{n_given:g}", field="sea")
    n = int(n_given)
    fp = 1.0 / tp
    lo, hi = PERIOD_RANGE_S  # the default band, kept within a real sea's periods
    f = np.linspace(values.get("fmin", max(0.5 * fp, 1.0 / hi)),
                    values.get("fmax", min(3.0 * fp, 1.0 / lo)), n)
    if not (np.all(np.isfinite(f)) and f[0] > 0 and f[-1] > f[0]):
        raise InputError("need 0 < fmin < fmax", field="sea")
    if kind == "jonswap":
        s = jonswap(f, hs, tp, gamma)
        name = f"JONSWAP Hs {hs:g} m Tp {tp:g} s gamma {gamma:g}"
    else:
        s = pierson_moskowitz(f, hs, tp)
        name = f"Pierson-Moskowitz Hs {hs:g} m Tp {tp:g} s"
    seed = values.get("seed", 0.0)
    if not (seed == int(seed) and 0 <= seed < 2**32):
        raise InputError(f"seed {seed:g} is not a whole number in 0 to 2^32 - 1", field="sea")
    if not (f[0] * hi >= 1.0 and f[-1] * lo <= 1.0):
        raise InputError(f"the frequencies {f[0]:g}-{f[-1]:g} Hz reach periods outside "
                         f"{lo:g}-{hi:g} s (fmin >= {1 / hi:g} Hz, fmax <= {1 / lo:g} Hz)",
                         field="sea")
    sea = random_phase_sea(f, s, depth_m=depth, seed=int(seed),
                           name=f"{name} (seed {int(seed)})")
    # n components over [fmin, fmax] must resolve the asked spectrum: a grid too coarse
    # for its peak (fmax = 100 Hz with n = 48) asked Hs 3 m and made 0.013 m.
    got = sea.significant_height_m
    if abs(got / hs - 1.0) > HS_RESOLUTION:
        raise InputError(f"{n} components over {f[0]:.3g}-{f[-1]:.3g} Hz make Hs {got:.3g} m, "
                         f"not the asked {hs:g} m: the grid does not resolve the spectrum "
                         "(more components, or fmin/fmax nearer the peak)", field="sea")
    return sea


def _records(path: Path) -> list:
    """The records of an NDBC spectral file, parsed once per file version (a campaign
    picks thousands of records of one archive)."""
    st = path.stat()
    return _parsed(str(path.resolve()), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=8)
def _parsed(path: str, _mtime_ns: int, _size: int) -> list:
    return read_ndbc_spectrum(path)


def load_sea(src: SeaSource) -> tuple[SeaState, SeaReport]:
    """The sea described by ``src`` and a report of how it was made."""
    if src.format not in FORMATS:
        raise InputError(f"unknown format {src.format!r} (one of {', '.join(FORMATS)})",
                         field="format")
    if src.format == "parametric" or src.spec.split(":", 1)[0].lower() in ("jonswap", "pm"):
        sea = parse_parametric(src.spec)
        report = SeaReport("parametric", [sea.name])
        return sea, report
    path = regular_file(Path(src.spec).expanduser())
    if src.depth_m is not None:
        check_depth(src.depth_m, field="--depth")
    if not (isinstance(src.seed, int) and 0 <= src.seed < 2**32):
        raise InputError(f"seed {src.seed} is not a whole number in 0 to 2^32 - 1",
                         field="--seed")
    try:
        sea, report = _load_file(src, path)
    except InputError as exc:
        if exc.source is None:  # a check deep down that did not know the file
            raise InputError(exc.reason, source=path, line=exc.line, field=exc.field) from None
        raise
    check_depth(sea.depth_m, source=path)
    check_sea(sea, source=path)
    return sea, report


def check_sea(sea: SeaState, *, source: str | Path | None = None) -> None:
    """A sea a real ocean could have, whatever it was made from: its components within
    :func:`~.limits.check_components` (count, Hs, periods), and a surface that stays
    within any real sea's |eta| (30 m) over the first 10 minutes at the station
    (components in phase add up: 20 000 of them in phase made a wall of water)."""
    check_components(sea.period_s, sea.height_m, source=source)
    t = np.arange(0.0, CREST_CHECK_S, CREST_CHECK_DT_S)
    w = 2.0 * math.pi / sea.period_s
    crest, when = 0.0, 0.0
    for chunk in np.array_split(t, max(1, t.size * sea.n_components // 4_000_000)):
        eta = np.abs(np.cos(np.outer(chunk, w) - sea.phase_rad) @ (sea.height_m / 2.0))
        if eta.max() > crest:
            crest, when = float(eta.max()), float(chunk[int(np.argmax(eta))])
    if crest > MAX_ELEVATION_M:
        raise InputError(f"the surface reaches |eta| = {crest:.3g} m at t = {when:g} s (its "
                         f"{sea.n_components} components add up): beyond any real sea "
                         f"(|eta| <= {MAX_ELEVATION_M:g} m)", source=source, field="components")


#: The surface checked over the first ``CREST_CHECK_S`` at this step [s].
CREST_CHECK_S, CREST_CHECK_DT_S = 600.0, 0.25


def _load_file(src: SeaSource, path: Path) -> tuple[SeaState, SeaReport]:
    fmt = detect_format(path) if src.format == "auto" else src.format
    report = SeaReport(fmt)
    if fmt == "yaml":
        sea = load_sea_yaml(path)
        report.lines.append(f"{sea.n_components} components from {path}")
        return sea, report
    if fmt in ("ndbc-spec", "ndbc-stdmet") and src.depth_m is None:
        raise InputError("NDBC files do not give the water depth: give it (--depth)", source=path,
                         field="depth_m")
    if src.directions > 1 and fmt != "ndbc-spec":
        raise InputError(f"--directions spreads a directional NDBC spectrum's bands; a {fmt} "
                         "record has one direction per component", source=path,
                         field="directions")
    if fmt == "ndbc-spec":
        record = replace(pick_record(_records(path), src.time))  # directions go on a copy
        swdir, swr1 = path.with_suffix(".swdir"), path.with_suffix(".swr1")
        if swdir.is_file() and swr1.is_file():
            attach_directions(record, swdir, swr1)
            report.lines.append(f"directions from {swdir.name} and {swr1.name}: in-line part "
                                "of each band used by the 2-D model")
        sea = spectral_sea(record, depth_m=float(src.depth_m), seed=src.seed,  # type: ignore[arg-type]
                           x_heading_deg=src.x_heading_deg)
        if src.directions > 1:
            if record.spread_deg is None:
                raise InputError(f"--directions needs the directional files {swdir.name} and "
                                 f"{swr1.name} beside the spectrum", source=path,
                                 field="directions")
            bands = kept_bands(record)
            sea = short_crested(sea, np.radians(np.nan_to_num(record.spread_deg[bands])),
                                n_directions=src.directions, seed=src.seed + 1)
            report.lines.append(f"short-crested: each band over {src.directions} directions "
                                f"(its spreading from {swr1.name})")
        report.hs_source_m = record.hs_m
        report.lines.append(f"record {record.time:%Y-%m-%d %H:%M} UTC (line {record.line}), "
                            f"{record.f_hz.size} bands, Hs 4 sqrt(m0) = {record.hs_m:.3f} m, "
                            f"Tp {record.peak_period_s:.1f} s; random phases, seed {src.seed}")
        return sea, report
    if fmt == "ndbc-stdmet":
        record = pick_record(read_ndbc_stdmet(path), src.time)
        sea = stdmet_sea(record, str(path), depth_m=float(src.depth_m), seed=src.seed)  # type: ignore[arg-type]
        report.hs_source_m = record.wvht_m
        report.lines.append(f"record {record.time:%Y-%m-%d %H:%M} UTC (line {record.line}): "
                            f"WVHT {record.wvht_m:g} m, DPD {record.dpd_s:g} s, "
                            f"APD {record.apd_s:g} s, MWD {record.mwd_deg:g} deg -> JONSWAP")
        return sea, report
    rec = read_elevation(path, fmt)
    start = None
    if src.time is not None:
        if rec.epoch is None:
            raise InputError("the record has no absolute time; cannot pick --time", source=path,
                             field="time")
        start = (src.time - rec.epoch).total_seconds()
    d = decompose(rec, src.components, depth_m=src.depth_m if src.depth_m else rec.depth_m,
                  window_s=src.window_s, gap_policy=src.gap_policy, max_gap_s=src.max_gap_s,
                  resample=src.resample, start_s=start)
    sea = d.sea
    if src.preserve_energy:
        scale = math.sqrt(d.variance_m2 / np.sum(d.sea.height_m**2 / 8.0))
        sea = replace(sea, height_m=sea.height_m * scale,
                      name=sea.name + f", heights scaled x{scale:.3f} to keep the variance")
    report.decomposition = d
    report.hs_source_m = d.hs_record_m
    report.lines.extend(d.notes)
    return sea, report


__all__ = ["FORMATS", "SeaReport", "SeaSource", "detect_format", "load_sea", "parse_parametric",
           "parse_time"]
