"""The flights of a fleet: a folder of FDR files, or a manifest CSV with one row per flight.

A folder: every ``*.csv`` file directly in it is one flight, named by its file stem, read with
the command's mapping and aircraft (or the pipeline config's). A folder that holds a
``manifest.csv`` is read as that manifest.

A manifest (``manifest.csv``, UTF-8, a header line; ``#`` starts a comment line)::

    flight,path,mapping,aircraft,runway_heading_deg,field_elevation_ft
    F001,fdr/F001.csv,neurofuzzy,737,53.0,0.0
    F002,/data/a330/F002.csv,a330,a330,,

``path`` is required; relative paths are relative to the manifest's folder. ``flight`` (a name
of letters, digits, ``-``, ``_`` and ``.``; default the file stem) must be unique. ``mapping``,
``aircraft`` (a built-in name or a YAML path, relative to the manifest), ``runway_heading_deg``
(true, [0, 360)) and ``field_elevation_ft`` ([-1500, 15000] ft) may be empty: the command's
value, else the pipeline config's, else what the file says. Any other column is an error. Every
error names the file, the line and the column.

A listed FDR file that does not exist is not a manifest error: that flight fails with its error
line and the others run (:mod:`neurofuzzy.fleet.run`).
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

__all__ = ["FlightSpec", "MANIFEST_COLUMNS", "MANIFEST_NAME", "load_flights"]

MANIFEST_NAME = "manifest.csv"
#: Manifest columns, in their documented order; only ``path`` is required.
MANIFEST_COLUMNS = ("flight", "path", "mapping", "aircraft", "runway_heading_deg", "field_elevation_ft")
_FLIGHT_ID = re.compile(r"^[A-Za-z0-9_.-]+$")
_RANGES = {"runway_heading_deg": (0.0, 360.0, "deg"), "field_elevation_ft": (-1500.0, 15000.0, "ft")}


@dataclass(frozen=True)
class FlightSpec:
    """One flight: its name, its FDR file and the facts the manifest gives for it (``None``:
    not given; the command's or the config's value applies)."""

    flight: str
    path: Path
    mapping: str | None = None
    aircraft: str | None = None
    runway_heading_deg: float | None = None
    field_elevation_ft: float | None = None
    origin: str = ""  # where it was listed: "<manifest> line <n>", or the folder's file


def _flight_id(value: str, where: str) -> str:
    if not _FLIGHT_ID.match(value):
        raise ValueError(f"{where}: column flight: {value!r} is not a flight name "
                         "(letters, digits, '-', '_', '.')")
    return value


def _number(value: str, column: str, where: str) -> float | None:
    if value == "":
        return None
    try:
        number = float(value)
    except ValueError:
        raise ValueError(f"{where}: column {column}: expected a number, got {value!r}") from None
    lo, hi, unit = _RANGES[column]
    if not math.isfinite(number) or not lo <= number <= hi or (column == "runway_heading_deg" and number == hi):
        bracket = ")" if column == "runway_heading_deg" else "]"
        raise ValueError(f"{where}: column {column}: {value} {unit} is outside [{lo:g}, {hi:g}{bracket}")
    return number


def _config_name(value: str, base: Path) -> str | None:
    """A mapping or aircraft value: a built-in name stays a name, a YAML path is made absolute."""
    if value == "":
        return None
    if value.endswith((".yaml", ".yml")) and not Path(value).is_absolute():
        return str(base / value)
    return value


def _read_manifest(path: Path) -> list[FlightSpec]:
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
    lines = [(n, line) for n, line in enumerate(text.splitlines(), start=1)
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise ValueError(f"{path}: empty manifest; expected a header line with at least the column path")
    rows = list(csv.reader([line for _, line in lines]))
    header = [h.strip() for h in rows[0]]
    where = f"{path} line {lines[0][0]}"
    unknown = [h for h in header if h not in MANIFEST_COLUMNS]
    if unknown:
        raise ValueError(f"{where}: unknown column(s) {unknown}; a manifest has the columns {list(MANIFEST_COLUMNS)}")
    duplicated = sorted({h for h in header if header.count(h) > 1})
    if duplicated:
        raise ValueError(f"{where}: column(s) {duplicated} appear more than once")
    if "path" not in header:
        raise ValueError(f"{where}: no column path (the FDR file of each flight); columns: {header}")
    specs: list[FlightSpec] = []
    seen: dict[str, str] = {}
    for (number, _), cells in zip(lines[1:], rows[1:]):
        where = f"{path} line {number}"
        if len(cells) != len(header):
            raise ValueError(f"{where}: {len(cells)} field(s), expected {len(header)} ({', '.join(header)})")
        row = {h: c.strip() for h, c in zip(header, cells)}
        if row["path"] == "":
            raise ValueError(f"{where}: column path: empty; every flight needs its FDR file")
        file = Path(row["path"])
        file = file if file.is_absolute() else path.parent / file
        flight = _flight_id(row.get("flight") or file.stem, where)
        if flight in seen:
            raise ValueError(f"{where}: column flight: {flight!r} is already the flight of {seen[flight]}; "
                             "flight names must be unique (add a flight column)")
        seen[flight] = where
        specs.append(FlightSpec(
            flight=flight, path=file,
            mapping=_config_name(row.get("mapping", ""), path.parent),
            aircraft=_config_name(row.get("aircraft", ""), path.parent),
            runway_heading_deg=_number(row.get("runway_heading_deg", ""), "runway_heading_deg", where),
            field_elevation_ft=_number(row.get("field_elevation_ft", ""), "field_elevation_ft", where),
            origin=where,
        ))
    if not specs:
        raise ValueError(f"{path}: the manifest lists no flight (a header and no rows)")
    return specs


def _read_folder(folder: Path) -> list[FlightSpec]:
    files = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() == ".csv")
    if not files:
        raise ValueError(f"{folder}: no FDR files (*.csv) in this folder and no {MANIFEST_NAME}")
    specs, seen = [], {}
    for file in files:
        flight = _flight_id(file.stem, str(file))
        if flight in seen:
            raise ValueError(f"{file}: flight name {flight!r} is also the name of {seen[flight]}; "
                             "rename one, or list them in a manifest with a flight column")
        seen[flight] = file
        specs.append(FlightSpec(flight, file, origin=str(file)))
    return specs


def load_flights(source: str | Path, *, check_configs: bool = True) -> list[FlightSpec]:
    """The flights of ``source`` (a folder of FDR files or a manifest CSV; module docstring),
    in the folder's file order or the manifest's row order.

    ``check_configs``: resolve each distinct mapping and aircraft the manifest names
    (:func:`~neurofuzzy.flight.fdr.load_mapping`, :func:`~neurofuzzy.flight.aircraft.load_aircraft`)
    so that a misspelt name is an error naming its line, before any flight runs.

    Raises:
        FileNotFoundError: ``source`` does not exist.
        ValueError: a malformed manifest or folder, naming the file, line and column.
    """
    source = Path(source)
    if not source.exists():
        raise FileNotFoundError(f"fleet source {source} does not exist (a folder of FDR files or a manifest CSV)")
    if source.is_dir():
        manifest = source / MANIFEST_NAME
        specs = _read_manifest(manifest) if manifest.is_file() else _read_folder(source)
    else:
        specs = _read_manifest(source)
        manifest = source
    if check_configs and manifest.is_file():
        _check_configs(specs, manifest)
    return specs


def _check_configs(specs: list[FlightSpec], manifest: Path) -> None:
    from neurofuzzy.flight.aircraft import load_aircraft
    from neurofuzzy.flight.fdr import load_mapping

    checked: set[tuple[str, str]] = set()
    for spec in specs:
        for column, loader in (("mapping", load_mapping), ("aircraft", load_aircraft)):
            value = getattr(spec, column)
            if value is None or (column, value) in checked:
                continue
            try:
                loader(value)
            except (ValueError, TypeError, FileNotFoundError) as exc:
                raise ValueError(f"{spec.origin}: column {column}: {exc}") from exc
            checked.add((column, value))
