"""Readers for real buoy records: surface-elevation time series and NDBC spectra.

Time series (→ :class:`ElevationRecord`, decomposed by :mod:`decompose`):

* CDIP NetCDF4, group ``XYZ`` (``z``, ``FlagPrimary``, ``t`` in ns since an epoch);
* CDIP's CSV export of that group (``time_utc, t_s, x_m, y_m, z_m, flag_primary``);
* Sofar Spotter ``*_FLT.csv`` (``millis, GPS_Epoch_Time(s), outx(mm), outy(mm),
  outz(mm)`` and a flag column; rows flagged ``I``, initialising, are dropped);
* plain CSV of (time [s], elevation [m]), with or without a header row.

Spectra (→ :class:`SpectralRecord`, made into a sea by :func:`spectral_sea`):

* NDBC realtime2 ``.data_spec`` (``Sep_Freq`` then pairs ``S (f)``, newest first);
* NDBC historical ``swden`` (header of frequencies; minute column optional;
  two-digit 19xx years in the oldest files);
* NDBC directional ``swdir``/``swdir2`` (alpha1/alpha2, degrees true, "from")
  and ``swr1``/``swr2`` (r1/r2), per band;
* NDBC standard meteorological ``.txt`` (WVHT, DPD, APD, MWD) → a parametric sea.

Missing values (``MM``, 99, 999, NaN, CDIP flags, blanks) are handled; a
malformed file raises :class:`InputError` naming file, line and reason.
"""

from __future__ import annotations

import csv
import gzip
import io
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..inputs import MAX_INPUT_BYTES, decode_text, read_bytes, regular_file
from .limits import MAX_ELEVATION_M, PERIOD_RANGE_S, check_hs, check_period
from .spectra import jonswap, random_phase_sea
from .waves import SeaState

FloatArray = NDArray[np.float64]
R = TypeVar("R", "SpectralRecord", "StdmetRecord")
#: NDBC's fill values of a missing measurement, by column (its file descriptions; the
#: realtime2 and historical files use the same); ``MM`` is missing in every column.
NDBC_FILLS: dict[str, tuple[float, ...]] = {
    "WVHT": (99.0,), "DPD": (99.0,), "APD": (99.0,), "MWD": (999.0,),
    # a band's density, alpha1/2 or r1/2 in the raw spectral files (data/README.md; a
    # density of 99 m^2/Hz is a storm's, not a fill)
    "spectral": (999.0, 9999.0),
}
#: Any column's fill values where no column is known (the union of NDBC's).
MISSING = (99.0, 999.0, 9999.0)


@dataclass
class ElevationRecord:
    """A surface-elevation record: times [s after ``epoch``], elevation [m], usable mask."""

    t_s: FloatArray
    eta_m: FloatArray
    valid: NDArray[np.bool_]
    epoch: datetime | None
    source: str
    kind: str
    depth_m: float | None = None
    notes: list[str] = field(default_factory=list)
    #: the file line of each sample (text formats), for errors that name it
    lines: NDArray[np.int64] | None = None

    @property
    def sample_rate_hz(self) -> float:
        return float(1.0 / np.median(np.diff(self.t_s)))


def _open_text(path: Path) -> list[str]:
    """The file's lines (:mod:`inputs`: a regular file, bounded, UTF-8 with or without a
    BOM); gzip-compressed files (NDBC serves ``.gz``) are read through, to the same bound."""
    raw = read_bytes(path)
    if raw[:2] == b"\x1f\x8b":
        try:
            with gzip.GzipFile(fileobj=io.BytesIO(raw)) as gz:
                raw = gz.read(MAX_INPUT_BYTES + 1)
        except (OSError, EOFError, gzip.BadGzipFile) as exc:
            raise InputError(f"a damaged gzip file ({exc})", source=path) from None
        if len(raw) > MAX_INPUT_BYTES:
            raise InputError(f"unpacks to more than {MAX_INPUT_BYTES / 1e6:.0f} MB", source=path)
    return decode_text(raw, path).splitlines()


MAX_TIME_S = 1e10  # about 317 years: no record's time (relative or Unix epoch) is larger


def _time(token: str, *, source: Path, line: int, field_name: str) -> float:
    """A sample time [s]: finite and within +-MAX_TIME_S, else an error (NDBC's
    missing-value markers such as 99.0 are real times here)."""
    try:
        value = float(token.strip())
    except ValueError:
        raise InputError(f"not a number: {token.strip()!r}", source=source, line=line,
                         field=field_name) from None
    if not (math.isfinite(value) and abs(value) <= MAX_TIME_S):
        raise InputError(f"time {token.strip()!r} is not a finite time within "
                         f"{MAX_TIME_S:g} s", source=source, line=line, field=field_name)
    return value


def _float(token: str, *, source: Path, line: int, field_name: str,
           fills: tuple[float, ...] | None = None) -> float:
    """A value; blank or ``MM`` is missing (NaN), and so is a value equal to one of
    ``fills`` (the column's own fill values, e.g. NDBC's 99.00 for WVHT; default
    :data:`MISSING`). Infinite is an error, not a missing value."""
    token = token.strip()
    if token == "" or token == "MM":
        return math.nan
    try:
        value = float(token)
    except ValueError:
        raise InputError(f"not a number: {token!r}", source=source, line=line,
                         field=field_name) from None
    if math.isinf(value):
        raise InputError(f"{token!r} is not a finite value", source=source, line=line,
                         field=field_name)
    if value in (MISSING if fills is None else fills):
        return math.nan
    return value


# ------------------------------------------------------------------ time series


def _attr_text(value: object) -> str:
    """A NetCDF text attribute, stored as bytes, a string or a one-element array of either."""
    if isinstance(value, np.ndarray) and value.size == 1:
        value = value.reshape(-1)[0]
    if isinstance(value, bytes | np.bytes_):
        return bytes(value).decode("utf-8", errors="replace")
    return str(value)


def _dataset(group: object, name: str, where: str, source: Path) -> np.ndarray:
    """A 1-D numeric dataset of ``group``; anything else one line naming it."""
    import h5py

    item = group.get(name) if isinstance(group, h5py.Group) else None  # type: ignore[attr-defined]
    if not isinstance(item, h5py.Dataset):
        raise InputError(f"no dataset {name!r} in {where}", source=source, field=f"{where}/{name}")
    if item.dtype.kind not in "iuf" or item.ndim != 1:
        raise InputError(f"expected a 1-D numeric variable, found {item.ndim}-D of type "
                         f"{item.dtype}", source=source, field=f"{where}/{name}")
    return np.asarray(item[...])


def read_cdip_netcdf(path: str | Path) -> ElevationRecord:
    """Vertical displacement of a CDIP NetCDF4 file's ``XYZ`` group."""
    import h5py

    p = regular_file(path)
    try:
        with h5py.File(p, "r") as f:
            xyz = f.get("XYZ")
            if not isinstance(xyz, h5py.Group):
                raise InputError("not a CDIP NetCDF file: no XYZ group", source=p, field="XYZ")
            z = _dataset(xyz, "z", "XYZ", p).astype(float)
            flags = _dataset(xyz, "FlagPrimary", "XYZ", p)
            t_raw = _dataset(xyz, "t", "XYZ", p)
            units = _attr_text(xyz["t"].attrs.get("units", b""))
            depth = None
            meta = f.get("Meta")
            if isinstance(meta, h5py.Group) and "WaterDepth" in meta:
                wd = meta["WaterDepth"]
                if not isinstance(wd, h5py.Dataset) or wd.dtype.kind not in "iuf" or wd.size != 1:
                    raise InputError("expected one number (the depth in m)", source=p,
                                     field="Meta/WaterDepth")
                depth = float(np.asarray(wd[...]).reshape(-1)[0])
    except OSError as exc:
        raise InputError(f"not a CDIP NetCDF file: not readable as NetCDF4/HDF5 ({exc})",
                         source=p) from None
    if not (z.size == flags.size == t_raw.size):
        raise InputError(f"XYZ variables differ in length: t {t_raw.size}, z {z.size}, "
                         f"FlagPrimary {flags.size}", source=p, field="XYZ")
    m = re.match(r"(\w+) since (.+)$", units.strip())
    scale = {"nanoseconds": 1e-9, "microseconds": 1e-6, "milliseconds": 1e-3,
             "seconds": 1.0}.get(m.group(1)) if m else None
    if scale is None or m is None:
        raise InputError(f"unexpected time units {units!r} (expected '<unit> since <date>')",
                         source=p, field="XYZ/t")
    try:
        epoch = _parse_time(m.group(2))
    except ValueError:
        raise InputError(f"the epoch of the time units is not a date: {m.group(2)!r}",
                         source=p, field="XYZ/t") from None
    t = t_raw.astype(float) * scale
    bad = np.nonzero(~(np.isfinite(t) & (np.abs(t) <= MAX_TIME_S)))[0]
    if bad.size:
        raise InputError(f"time {t_raw[bad[0]]} {m.group(1)} (sample {int(bad[0])}) is not a "
                         f"finite time within {MAX_TIME_S:g} s", source=p, field="XYZ/t")
    # CDIP primary flags: 1 good, 2 not evaluated (usable); 3 questionable, 4 bad, 9 missing.
    valid = np.isin(flags, (1, 2)) & np.isfinite(z)
    if depth is not None and not (math.isfinite(depth) and depth > 0):
        depth = None
    return ElevationRecord(t, z, valid, epoch, str(p), "cdip-netcdf", depth_m=depth)


def _parse_time(text: str) -> datetime:
    """A UTC time from ISO 8601 text: with an offset (``+00:00``, ``Z``, ``-07:00``:
    converted to UTC) or without (taken as UTC); up to 9 fractional digits."""
    text = text.strip()
    try:
        when = datetime.fromisoformat(re.sub(r"(\.\d{6})\d+", r"\1", text))
    except ValueError:
        pass
    else:
        return when.replace(tzinfo=UTC) if when.tzinfo is None else when.astimezone(UTC)
    text = text.replace("Z", "")
    for fmt in ("%Y-%m-%d %H:%M:%S.%f", "%Y-%m-%d %H:%M:%S", "%Y-%m-%dT%H:%M:%S.%f",
                "%Y-%m-%dT%H:%M:%S", "%Y-%m-%d %H:%M", "%Y-%m-%dT%H:%M", "%Y-%m-%d"):
        try:
            # Python parses only 6 fractional digits; NetCDF epochs may carry 9.
            t = re.sub(r"(\.\d{6})\d+", r"\1", text)
            return datetime.strptime(t, fmt).replace(tzinfo=UTC)
        except ValueError:
            continue
    raise ValueError(f"not a time: {text!r}")


def parse_time(text: str, field_name: str = "--time") -> datetime:
    """A UTC time from ISO-like text (one-line InputError otherwise)."""
    try:
        return _parse_time(text)
    except ValueError as exc:
        raise InputError(str(exc), field=field_name) from None


def _csv_rows(path: Path) -> tuple[list[str], list[tuple[int, list[str]]]]:
    lines = _open_text(path)
    rows = [(i + 1, next(csv.reader([line]))) for i, line in enumerate(lines) if line.strip()]
    if not rows:
        raise InputError("empty file", source=path)
    return rows[0][1], rows[1:]


def read_cdip_csv(path: str | Path) -> ElevationRecord:
    """CDIP's CSV export of the XYZ group (blank values and flag 9 are missing)."""
    p = Path(path)
    header, rows = _csv_rows(p)
    names = [h.strip() for h in header]
    need = ("time_utc", "t_s", "z_m", "flag_primary")
    for n in need:
        if n not in names:
            raise InputError(f"missing column {n!r} (have {', '.join(names)})", source=p,
                             line=1)
    it, iz, iflag, itime = (names.index(n) for n in ("t_s", "z_m", "flag_primary",
                                                     "time_utc"))
    t, z, ok, at = [], [], [], []
    epoch = None
    for line, row in rows:
        if len(row) != len(names):
            raise InputError(f"expected {len(names)} columns, got {len(row)}", source=p,
                             line=line)
        at.append(line)
        t.append(_time(row[it], source=p, line=line, field_name="t_s"))
        z.append(_float(row[iz], source=p, line=line, field_name="z_m", fills=()))
        flag = row[iflag].strip()
        ok.append(flag in ("1", "2") and math.isfinite(z[-1]))
        if epoch is None and row[itime].strip():
            try:
                epoch = _parse_time(row[itime]) - timedelta(seconds=t[-1])
            except (ValueError, OverflowError):
                raise InputError(f"not a time: {row[itime]!r}", source=p, line=line,
                                 field="time_utc") from None
    return ElevationRecord(np.array(t), np.array(z), np.array(ok, dtype=bool), epoch, str(p),
                           "cdip-csv", lines=np.array(at, dtype=np.int64))


def read_spotter_flt(path: str | Path) -> ElevationRecord:
    """Sofar Spotter raw displacement (``*_FLT.csv``), initialising rows dropped, mm -> m."""
    p = Path(path)
    header, rows = _csv_rows(p)
    names = [h.strip() for h in header]
    try:
        it = names.index("GPS_Epoch_Time(s)")
        iz = names.index("outz(mm)")
    except ValueError:
        raise InputError("not a Spotter FLT file (needs GPS_Epoch_Time(s) and outz(mm))",
                         source=p, line=1) from None
    t, z, at = [], [], []
    dropped = 0
    for line, row in rows:
        if len(row) <= iz:
            raise InputError(f"expected at least {iz + 1} columns, got {len(row)}", source=p,
                             line=line)
        flag = row[-1].strip() if len(row) > len(names) - 1 else ""
        if flag == "I":
            dropped += 1
            continue
        at.append(line)
        t.append(_time(row[it], source=p, line=line, field_name="GPS_Epoch_Time(s)"))
        z.append(_float(row[iz], source=p, line=line, field_name="outz(mm)", fills=()) / 1000.0)
    if not t:
        raise InputError("no samples after dropping initialising rows", source=p)
    t_arr = np.array(t)
    try:
        epoch = datetime.fromtimestamp(float(t_arr[0]), tz=UTC)
    except (ValueError, OverflowError, OSError):
        raise InputError(f"GPS epoch time {t_arr[0]:g} s is not a date", source=p,
                         field="GPS_Epoch_Time(s)") from None
    rec = ElevationRecord(t_arr - t_arr[0], np.array(z), np.isfinite(z), epoch, str(p),
                          "spotter", lines=np.array(at, dtype=np.int64))
    rec.notes.append(f"dropped {dropped} initialising rows (flag I)")
    return rec


def read_elevation_csv(path: str | Path) -> ElevationRecord:
    """Plain CSV: time [s] and elevation [m] in the first two columns (header optional)."""
    p = Path(path)
    lines = _open_text(p)
    t, z, at = [], [], []
    for i, line in enumerate(lines, start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cells = [c.strip() for c in line.replace(";", ",").split(",")]
        if len(cells) < 2:
            raise InputError("expected two columns: time [s], elevation [m]", source=p, line=i)
        if not t and not _looks_numeric(cells[0]):
            continue  # a header row
        at.append(i)
        t.append(_time(cells[0], source=p, line=i, field_name="time"))
        z.append(_float(cells[1], source=p, line=i, field_name="elevation", fills=()))
    if len(t) < 8:
        raise InputError(f"too few samples ({len(t)}) for a decomposition", source=p)
    t_arr = np.array(t)
    return ElevationRecord(t_arr - t_arr[0], np.array(z), np.isfinite(z), None, str(p), "csv",
                           lines=np.array(at, dtype=np.int64))


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# ------------------------------------------------------------------ NDBC spectra


@dataclass
class SpectralRecord:
    """One spectrum: time, band centre frequencies [Hz], density [m^2/Hz], and optionally
    per-band mean direction alpha1 [deg true, from] and spreading [deg]."""

    time: datetime
    f_hz: FloatArray
    s_m2_hz: FloatArray
    source: str
    line: int
    direction_deg: FloatArray | None = None
    spread_deg: FloatArray | None = None

    @property
    def hs_m(self) -> float:
        """4 sqrt(m0) over the bands (band widths as in :func:`band_widths`)."""
        s = np.nan_to_num(self.s_m2_hz)
        return float(4.0 * math.sqrt(np.sum(s * band_widths(self.f_hz))))

    @property
    def peak_period_s(self) -> float:
        return float(1.0 / self.f_hz[int(np.nanargmax(self.s_m2_hz))])


def band_widths(f_hz: FloatArray) -> FloatArray:
    """Widths of bands centred at ``f_hz``: edges halfway between centres (ends mirrored)."""
    f = np.asarray(f_hz, dtype=float)
    mid = (f[1:] + f[:-1]) / 2
    edges = np.concatenate([[f[0] - (mid[0] - f[0])], mid, [f[-1] + (f[-1] - mid[-1])]])
    return np.diff(edges)


#: No buoy record is older (NDBC's moored buoys began in the 1970s).
FIRST_RECORD = datetime(1970, 1, 1, tzinfo=UTC)
_PAIR = re.compile(r"([-+]?\d*\.?\d+(?:[eE][-+]?\d+)?|MM)\s*\(\s*(\d*\.?\d+)\s*\)")


def _time_of(tokens: list[str], has_minute: bool, *, source: Path, line: int) -> datetime:
    """A row's UTC time. NDBC's two-digit years are all 19xx (only a two-digit token is
    one); a year before the first buoy (1970) or a time after tomorrow is an error."""
    try:
        year = int(tokens[0])
        if len(tokens[0].lstrip("+-")) == 2:
            year += 1900
        month, day, hour = int(tokens[1]), int(tokens[2]), int(tokens[3])
        minute = int(tokens[4]) if has_minute else 0
        when = datetime(year, month, day, hour, minute, tzinfo=UTC)
    except (ValueError, IndexError, OverflowError):
        raise InputError(f"bad date/time {' '.join(tokens[:5])!r}", source=source,
                         line=line) from None
    if not FIRST_RECORD <= when <= datetime.now(UTC) + timedelta(days=1):
        raise InputError(f"date {when:%Y-%m-%d %H:%M} UTC is not of a buoy record (before "
                         f"{FIRST_RECORD:%Y} or in the future)", source=source, line=line,
                         field="date")
    return when


def _check_bands(freqs: FloatArray, source: Path, line: int) -> None:
    """No band shorter than any real sea's period (:data:`limits.PERIOD_RANGE_S`; a
    band of a 5 Hz column is a misplaced value, not a wave), nor at 0 Hz. Bands
    longer than its longest period (NDBC's 0.02 Hz, 50 s) are read and left out of
    the sea (:func:`spectral_sea`)."""
    lo, _ = PERIOD_RANGE_S
    bad = np.nonzero(~((freqs > 0) & (freqs * lo <= 1.0)))[0]
    if bad.size:
        f = float(freqs[bad[0]])
        raise InputError(f"band at {f:g} Hz is a period of {1 / f if f > 0 else math.inf:.4g} s,"
                         f" shorter than any sea's ({lo:g} s)", source=source, line=line,
                         field=f"band {f:g} Hz")


def read_ndbc_pairs(path: str | Path) -> list[SpectralRecord]:
    """NDBC realtime2 files of ``value (freq)`` pairs (.data_spec, .swdir, .swr1, ...).

    For ``.data_spec`` the value is S(f) [m^2/Hz] after a ``Sep_Freq`` column;
    for the directional files it is alpha [deg] or r [-]. 999 / MM are NaN.
    """
    p = Path(path)
    lines = _open_text(p)
    records = []
    for i, line in enumerate(lines, start=1):
        if not line.strip() or line.startswith("#"):
            continue
        tokens = line.split()
        time = _time_of(tokens, True, source=p, line=i)
        body = line.split(None, 5)[5] if len(tokens) > 5 else ""
        pairs = _PAIR.findall(body)
        leftover = _PAIR.sub("", body).split()
        # .data_spec starts with Sep_Freq, the directional files do not; nothing else may remain.
        if not pairs or len(leftover) > 1 or (leftover and not _looks_numeric(leftover[0])):
            raise InputError("expected 'value (frequency)' pairs"
                             + (f", found {' '.join(leftover[:3])!r}" if leftover else ""),
                             source=p, line=i)
        values = np.array([math.nan if v == "MM" else float(v) for v, _ in pairs])
        freqs = np.array([float(f) for _, f in pairs])
        values[np.isin(values, NDBC_FILLS["spectral"])] = math.nan
        if np.any(np.diff(freqs) <= 0):
            raise InputError("frequencies must increase along a line", source=p, line=i)
        _check_bands(freqs, p, i)
        records.append(SpectralRecord(time, freqs, values, str(p), i))
    if not records:
        raise InputError("no data lines", source=p)
    return records


def read_ndbc_swden(path: str | Path) -> list[SpectralRecord]:
    """NDBC historical spectral density (``swden``): header ``YY MM DD hh [mm] f1 f2 ...``."""
    p = Path(path)
    lines = [(i, line) for i, line in enumerate(_open_text(p), start=1) if line.strip()]
    if not lines:
        raise InputError("empty file", source=p)
    head_line, head = lines[0]
    cols = head.lstrip("#").split()
    has_minute = len(cols) > 4 and cols[4].lower() == "mm"
    n_time = 5 if has_minute else 4
    try:
        freqs = np.array([float(c) for c in cols[n_time:]])
    except ValueError:
        raise InputError("header must list the band frequencies after the time columns",
                         source=p, line=head_line) from None
    if freqs.size == 0 or np.any(np.diff(freqs) <= 0):
        raise InputError("header frequencies must increase", source=p, line=head_line)
    _check_bands(freqs, p, head_line)
    records = []
    for i, line in lines[1:]:
        if line.startswith("#"):
            continue  # the units line of newer files
        tokens = line.split()
        if len(tokens) != n_time + freqs.size:
            raise InputError(f"expected {n_time + freqs.size} values, got {len(tokens)}",
                             source=p, line=i)
        time = _time_of(tokens, has_minute, source=p, line=i)
        values = np.array([_float(tok, source=p, line=i, field_name=f"S({f:g} Hz)",
                                  fills=NDBC_FILLS["spectral"])
                           for tok, f in zip(tokens[n_time:], freqs, strict=True)])
        records.append(SpectralRecord(time, freqs, values, str(p), i))
    if not records:
        raise InputError("no data lines", source=p)
    return records


def read_ndbc_spectrum(path: str | Path) -> list[SpectralRecord]:
    """Either NDBC spectral layout, recognised by its first line."""
    p = Path(path)
    first = next((line for line in _open_text(p) if line.strip()), "")
    if "(" in first or first.rstrip().endswith(">"):
        return read_ndbc_pairs(p)
    return read_ndbc_swden(p)


def pick_record(records: list[R], when: datetime | None = None,
                tolerance_s: float = 3 * 3600.0) -> R:
    """The record (anything with a ``time``) nearest ``when`` (default: the newest).

    ``when`` more than ``tolerance_s`` from every record is an error, not the
    nearest record of another day (the archive spans what it spans)."""
    if when is None:
        return max(records, key=lambda r: r.time)
    best = min(records, key=lambda r: abs((r.time - when).total_seconds()))
    if abs((best.time - when).total_seconds()) > tolerance_s:
        first, last = min(r.time for r in records), max(r.time for r in records)
        src = getattr(best, "source", None)
        raise InputError(f"no record near {when:%Y-%m-%d %H:%M} UTC: the file spans "
                         f"{first:%Y-%m-%d %H:%M} to {last:%Y-%m-%d %H:%M} UTC",
                         source=src, field="--time")
    return best


def attach_directions(record: SpectralRecord, swdir: str | Path, swr1: str | Path) -> None:
    """Per-band mean direction alpha1 and spreading sqrt(2 (1 - r1)) (Kuik 1988), in degrees."""
    alpha = pick_record(read_ndbc_pairs(swdir), record.time)
    r1 = pick_record(read_ndbc_pairs(swr1), record.time)
    for other, name in ((alpha, "swdir"), (r1, "swr1")):
        if other.f_hz.size != record.f_hz.size or not np.allclose(other.f_hz, record.f_hz):
            raise InputError(f"{name} bands differ from the spectrum's", source=other.source,
                             line=other.line)
    for other, name, lo, hi in ((alpha, "alpha1 [deg]", 0.0, 360.0), (r1, "r1", 0.0, 1.0)):
        v = other.s_m2_hz
        bad = np.nonzero(~np.isnan(v) & ~((v >= lo) & (v <= hi)))[0]
        if bad.size:
            k = int(bad[0])
            raise InputError(f"{name} {v[k]:g} at {other.f_hz[k]:g} Hz is outside "
                             f"[{lo:g}, {hi:g}]", source=other.source, line=other.line,
                             field=f"{name} ({other.f_hz[k]:g} Hz)")
    record.direction_deg = alpha.s_m2_hz
    record.spread_deg = np.degrees(np.sqrt(np.clip(2.0 * (1.0 - r1.s_m2_hz), 0.0, None)))


def check_density(record: SpectralRecord) -> None:
    """Spectral densities are finite and >= 0 (NaN = a missing band), and 4 sqrt(m0)
    is a real sea's Hs; else an error naming the file, line and band."""
    s = record.s_m2_hz
    if record.f_hz.size < 2:
        raise InputError(f"a spectrum needs at least 2 bands, this line has {record.f_hz.size}",
                         source=record.source, line=record.line)
    bad = np.nonzero(~np.isnan(s) & ~((s >= 0) & np.isfinite(s)))[0]
    if bad.size:
        i = int(bad[0])
        raise InputError(f"spectral density {s[i]:.4g} m^2/Hz at {record.f_hz[i]:g} Hz: must be "
                         "finite and >= 0", source=record.source, line=record.line,
                         field=f"S({record.f_hz[i]:g} Hz)")
    with np.errstate(over="ignore", invalid="ignore"):
        m0 = float(np.sum(np.nan_to_num(s) * band_widths(record.f_hz)))
    check_hs(4.0 * math.sqrt(m0) if math.isfinite(m0) else math.inf, source=record.source,
             line=record.line, field="Hs = 4 sqrt(m0)")


def check_elevations(rec: ElevationRecord) -> None:
    """Usable samples stay within any real sea's |eta| (30 m): a larger one is a
    fill value or a unit error that the file's flags call usable."""
    if np.asarray(rec.eta_m).size < 2:
        raise InputError(f"{np.asarray(rec.eta_m).size} sample(s): nothing to decompose",
                         source=rec.source)
    valid = np.asarray(rec.valid, dtype=bool)
    with np.errstate(invalid="ignore"):
        bad = np.nonzero(valid & ~(np.abs(np.asarray(rec.eta_m, dtype=float))
                                   <= MAX_ELEVATION_M))[0]
    if bad.size:
        i = int(bad[0])
        raise InputError(f"elevation {rec.eta_m[i]:.6g} m at t = {rec.t_s[i]:.3f} s (sample "
                         f"{i}) is beyond any real sea (|eta| <= {MAX_ELEVATION_M:g} m): a fill "
                         f"value or unit error marked usable ({int(bad.size)} such samples)",
                         source=rec.source, field="elevation")


def kept_bands(record: SpectralRecord) -> NDArray[np.bool_]:
    """The bands a sea is made of: with energy, and within a real sea's periods (a
    longer one, e.g. NDBC's 0.02 Hz = 50 s, is left out)."""
    return (np.nan_to_num(record.s_m2_hz) > 0) & (record.f_hz * PERIOD_RANGE_S[1] >= 1.0)


def spectral_sea(record: SpectralRecord, *, depth_m: float, seed: int = 0,
                 x_heading_deg: float | None = None) -> SeaState:
    """One component per band, amplitude sqrt(2 S df), seeded random phases (NDBC gives none).

    With directions attached, each component travels towards alpha1 + 180 deg;
    ``x_heading_deg`` is the compass heading of the model's +x axis (default: the
    energy-weighted mean travel direction, so the dominant waves run along x); the
    model's directions are counterclockwise from +x (y to its left, REP-103).
    """
    check_density(record)
    s = np.nan_to_num(record.s_m2_hz)
    keep = kept_bands(record)
    if not np.any(keep):
        raise InputError("the spectrum holds no energy", source=record.source, line=record.line)
    f = record.f_hz
    widths = band_widths(f)
    amp = np.sqrt(2.0 * s * widths)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(-math.pi, math.pi, f.size)
    direction = np.zeros(f.size)
    if record.direction_deg is not None:
        towards = np.radians(np.nan_to_num(record.direction_deg, nan=0.0) + 180.0)
        if x_heading_deg is None:
            w = amp**2
            x_heading = math.atan2(np.sum(w * np.sin(towards)), np.sum(w * np.cos(towards)))
        else:
            x_heading = math.radians(x_heading_deg)
        # compass angles run clockwise, the model's counterclockwise (REP-103: y to the
        # left of x, z up): a wave heading right of +x has a negative direction
        direction = np.angle(np.exp(1j * (x_heading - towards)))
    when = record.time.strftime("%Y-%m-%d %H:%M UTC")
    return SeaState.from_components(
        1.0 / f[keep], 2.0 * amp[keep], phase[keep], direction[keep], depth_m=depth_m,
        name=f"{Path(record.source).name} {when} (random phases, seed {seed})",
        source=record.source)


# ------------------------------------------------------------------ stdmet


@dataclass
class StdmetRecord:
    time: datetime
    wvht_m: float
    dpd_s: float
    apd_s: float
    mwd_deg: float
    line: int


def read_ndbc_stdmet(path: str | Path) -> list[StdmetRecord]:
    """NDBC standard meteorological file; rows without WVHT or DPD are skipped."""
    p = Path(path)
    lines = _open_text(p)
    header = next(((i, line) for i, line in enumerate(lines, start=1)
                   if line.startswith("#")), None)
    if header is None:
        raise InputError("no '#YY MM DD ...' header line", source=p)
    cols = header[1].lstrip("#").split()
    try:
        idx = {n: cols.index(n) for n in ("WVHT", "DPD", "APD", "MWD")}
    except ValueError as exc:
        raise InputError(f"missing column {exc}", source=p, line=header[0]) from None
    has_minute = len(cols) > 4 and cols[4].lower() == "mm"
    out = []
    for i, line in enumerate(lines, start=1):
        if not line.strip() or line.startswith("#"):
            continue
        tok = line.split()
        if len(tok) != len(cols):  # a shifted column would read another's value
            raise InputError(f"expected {len(cols)} columns as the header names, got "
                             f"{len(tok)}", source=p, line=i)
        values = {n: _float(tok[j], source=p, line=i, field_name=n, fills=NDBC_FILLS[n])
                  for n, j in idx.items()}
        if not (math.isfinite(values["WVHT"]) and math.isfinite(values["DPD"])):
            continue
        check_hs(values["WVHT"], source=p, line=i, field="WVHT")
        check_period(values["DPD"], source=p, line=i, field="DPD")
        if math.isfinite(values["MWD"]) and not 0.0 <= values["MWD"] <= 360.0:
            raise InputError(f"a direction in degrees true (0-360), got {values['MWD']:g}",
                             source=p, line=i, field="MWD")
        out.append(StdmetRecord(_time_of(tok, has_minute, source=p, line=i), values["WVHT"],
                                values["DPD"], values["APD"], values["MWD"], i))
    if not out:
        raise InputError("no rows with both WVHT and DPD", source=p)
    return out


#: How far from a spectral record's time a stdmet row's MWD may be taken [s]: NDBC's
#: rows are 10-60 min apart, its spectra 30-60 min.
MWD_WINDOW_S = 1800.0


def nearest_mwd(rows: Sequence[StdmetRecord], times: Sequence[datetime],
                window_s: float = MWD_WINDOW_S) -> list[StdmetRecord | None]:
    """For each of ``times``, the row of ``rows`` with an MWD nearest to it, if within
    ``window_s``; None where no row is (MWD missing there, or the file does not reach)."""
    given = [r for r in rows if math.isfinite(r.mwd_deg)]
    if not given:
        return [None] * len(times)
    given.sort(key=lambda r: r.time)
    stamps = np.array([r.time.timestamp() for r in given])
    out: list[StdmetRecord | None] = []
    for t in times:
        ts = t.timestamp()
        j = int(np.searchsorted(stamps, ts))
        near = min((k for k in (j - 1, j) if 0 <= k < len(given)),
                   key=lambda k: abs(stamps[k] - ts))
        out.append(given[near] if abs(stamps[near] - ts) <= window_s else None)
    return out


def stdmet_sea(record: StdmetRecord, source: str, *, depth_m: float, gamma: float = 3.3,
               n_components: int = 48, seed: int = 0) -> SeaState:
    """A JONSWAP sea with Hs = WVHT and Tp = DPD (NDBC's dominant period), random phases."""
    if not (record.wvht_m > 0 and record.dpd_s > 0):
        raise InputError("WVHT and DPD must be > 0", source=source, line=record.line)
    fp = 1.0 / record.dpd_s
    f = np.linspace(0.5 * fp, 3.0 * fp, n_components)
    when = record.time.strftime("%Y-%m-%d %H:%M UTC")
    return random_phase_sea(f, jonswap(f, record.wvht_m, record.dpd_s, gamma),
                            depth_m=depth_m, seed=seed,
                            name=f"{Path(source).name} {when}: JONSWAP Hs {record.wvht_m:g} m "
                                 f"Tp {record.dpd_s:g} s (seed {seed})")
