"""Command-line options shared by ``analyse``, ``pipeline`` and ``process``: the pipeline config,
its ``--set`` overrides and the record facts, folded into one resolved :class:`PipelineConfig`."""

from __future__ import annotations

import argparse
from pathlib import Path

from neurofuzzy._paths import new_run_dir
from neurofuzzy.config import ConfigError
from neurofuzzy.pipeline.config import DEFAULT_CONFIG, PipelineConfig, config_to_dict, load_pipeline_config


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, default=None,
                        help=f"pipeline config YAML (default: the built-in defaults, written out in "
                             f"{DEFAULT_CONFIG.relative_to(DEFAULT_CONFIG.parents[1])}); a run folder's "
                             "config.yaml reproduces that run")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                        help="override one pipeline config value (repeatable), e.g. --set compat.gate_sigma=4")


def add_record_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--mapping", default=None,
                        help="FDR mapping: built-in name (neurofuzzy, a330) or YAML (default: the config's, "
                             "else detect the project's own layout)")
    parser.add_argument("--aircraft", default=None,
                        help="aircraft config: built-in name or YAML (default: the config's, else the 737)")
    parser.add_argument("--runway-heading", type=float, default=None, metavar="DEG",
                        help="true heading of the landing runway [deg] (record.runway_heading_deg)")
    parser.add_argument("--field-elevation", type=float, default=None, metavar="FT",
                        help="runway elevation above mean sea level [ft] (record.field_elevation_ft)")
    parser.add_argument("--touchdown-time", type=float, default=None, metavar="S",
                        help="touchdown time in the file's time base [s] (record.touchdown_time_s)")
    parser.add_argument("--allow-aircraft-mismatch", action="store_true",
                        help="process a record whose mapping names another type than the aircraft config")


def resolve_config(args: argparse.Namespace, **record_defaults) -> PipelineConfig:
    """The config file (or the defaults), then the record options given on the command line,
    then ``--set``; checked as a whole before anything runs.

    ``record_defaults``: record-section values the command supplies where neither the file nor
    the command line sets one (the pipeline's scenario aircraft).
    """
    raw = config_to_dict(load_pipeline_config(args.config)) if args.config is not None else {}
    record = raw.setdefault("record", {})
    for key, value in record_defaults.items():
        if record.get(key) is None:
            record[key] = value
    given = {
        "mapping": getattr(args, "mapping", None),
        "aircraft": getattr(args, "aircraft", None),
        "runway_heading_deg": getattr(args, "runway_heading", None),
        "field_elevation_ft": getattr(args, "field_elevation", None),
        "touchdown_time_s": getattr(args, "touchdown_time", None),
    }
    record.update({k: str(v) if isinstance(v, Path) else v for k, v in given.items() if v is not None})
    if getattr(args, "allow_aircraft_mismatch", False):
        record["allow_aircraft_mismatch"] = True
    return load_pipeline_config(raw, args.overrides)


def output_folder(out: Path | None, runs_dir: Path, name: str) -> Path:
    """``out`` when given (it must be a new or empty folder, and writable), else a new
    ``runs_dir/name`` (``name-2``, ... when taken); checked before any work starts."""
    if out is None:
        return new_run_dir(runs_dir, name)
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ConfigError(f"--out {out}: exists and is not an empty folder; name a new one")
    out.mkdir(parents=True, exist_ok=True)
    probe = out / ".write-test"
    try:
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise ConfigError(f"--out {out}: cannot write there ({exc.strerror})") from exc
    return out
