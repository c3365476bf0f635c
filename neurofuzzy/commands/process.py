"""``python -m neurofuzzy process FDR --out DIR``: the processing stages of ``analyse`` alone.

Reads the FDR file through its mapping, runs the compatibility check (EKF + RTS smoother) and
extracts the coefficients (the same stages as ``analyse``), then writes into DIR: ``state.csv``
(the state table), ``processed.csv`` (the processed table the models train on),
``table2_wind.csv`` (recorded against estimated wind, the paper's Table 2; needs the touchdown
time), ``fig1_flight_data.png``, ``fig2_trajectory.png``, ``fig3_heading.png`` (the paper's Figs.
1-3) and ``config.yaml``, ``diagnostics.json``. Tables are SI (radians, m/s); the figures use
degrees, knots and feet.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from neurofuzzy.flight.units import G0
from neurofuzzy.commands import COMMANDS
from neurofuzzy.commands._console import USER_ERRORS, error_line, plain, printed_warnings
from neurofuzzy.commands._options import add_config_arguments, add_record_arguments, output_folder, resolve_config

_K1_CONVENTIONS = ("chord", "semichord")


def add_parser(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("process", help=COMMANDS["process"], description=plain(__doc__))
    parser.add_argument("fdr", metavar="FDR", type=Path, help="FDR file (CSV)")
    add_record_arguments(parser)
    add_config_arguments(parser)
    parser.add_argument("--out", type=Path, required=True, help="output folder (new or empty)")
    parser.add_argument("--k1-convention", choices=_K1_CONVENTIONS, default=None,
                        help="coefficients.k1_convention: k1 = w cbar / V (chord, the paper's) or w cbar / (2V)")
    parser.add_argument("--harmonic-window", type=float, default=None,
                        help="coefficients.harmonic_fit.window: of the local harmonic fits for k1, k2 [s]")
    parser.add_argument("--engines", choices=["symmetric", "individual"], default=None,
                        help="coefficients.engines: thrust from the merged spool samples of all engines, or per engine")
    parser.add_argument("--no-side-force", action="store_true",
                        help="compat.side_force=false: the compatibility check without the side-force relation")
    return parser


@dataclass
class ProcessResult:
    """What :func:`process_fdr` produced: the stage results and the files written."""

    record: object
    compat: object
    coefficients: object
    figures: dict[Path, str] = field(default_factory=dict)

    @property
    def state(self):
        return self.compat.state

    @property
    def processed(self):
        return self.coefficients.processed

    @property
    def table2(self):
        return self.compat.table2


def process_fdr(fdr, config=None, out=None) -> ProcessResult:
    """The read, compat and coefficients stages of :func:`neurofuzzy.pipeline.analyse` on ``fdr``
    with the pipeline ``config`` (defaults when None); writes their tables and Figs. 1-3 into
    ``out`` unless it is None."""
    from neurofuzzy.pipeline.config import config_to_dict, load_pipeline_config
    from neurofuzzy.pipeline.stages import coefficients_stage, compat_stage, read_stage, write_processing

    config = load_pipeline_config(config)
    record = read_stage(fdr, config.record)
    compat = compat_stage(record, config.compat)
    coefficients = coefficients_stage(record, compat, config.coefficients)
    result = ProcessResult(record, compat, coefficients)
    if out is not None:
        out = Path(out)
        result.figures = write_processing(out, record, compat, coefficients)
        (out / "config.yaml").write_text(yaml.safe_dump(config_to_dict(config), sort_keys=False))
        (out / "diagnostics.json").write_text(json.dumps(
            {"record": record.diagnostics, "compat": compat.diagnostics, "coefficients": coefficients.diagnostics},
            indent=2, default=str) + "\n")
    return result


def run(args: argparse.Namespace) -> int:
    shortcuts = {"coefficients.k1_convention": args.k1_convention,
                 "coefficients.harmonic_fit.window": args.harmonic_window,
                 "coefficients.engines": args.engines,
                 "compat.side_force": False if args.no_side_force else None}
    args.overrides = [f"{k}={v}" for k, v in shortcuts.items() if v is not None] + args.overrides
    try:
        config = resolve_config(args)
        if not args.fdr.is_file():
            raise FileNotFoundError(f"FDR file {args.fdr} does not exist")
        out = output_folder(args.out, Path("."), "")
        with printed_warnings():
            result = process_fdr(args.fdr, config, out)
    except USER_ERRORS as exc:
        print(error_line("process", exc), file=sys.stderr)
        return 2
    state, processed = result.state, result.processed
    compat, coefficients = result.compat.diagnostics, result.coefficients.diagnostics
    rate = 1.0 / (processed["t"].iloc[1] - processed["t"].iloc[0])
    print(f"{args.fdr}: {len(processed)} rows at {rate:g} Hz, {int(processed['airborne'].sum())} airborne "
          f"({coefficients['airborne_source']}); aircraft {coefficients['aircraft']}")
    middle = state.iloc[len(state) // 2]
    print("biases: " + ", ".join(f"{c} {middle[c] / G0 * 1000:+.2f} milli-g" for c in ("b_ax", "b_ay", "b_aN"))
          + f", b_alpha {math.degrees(middle['b_alpha']):+.2f} deg, b_psi {math.degrees(middle['b_psi']):+.2f} deg")
    observability = compat.get("observability") or {}
    if observability:
        print(f"sideslip/crosswind observability: median {observability['median']:.2f} "
              f"(side-force relation {'on' if compat.get('side_force') else 'off'})")
    if result.table2 is None:
        print("no table2_wind.csv: the record has no touchdown time (give --touchdown-time), or no Table 2 "
              "time inside it", file=sys.stderr)
    print(f"thrust from {coefficients['spool']} ({config.coefficients.engines}); density from "
          f"{coefficients['density']}; k1 = w L / V with L = {coefficients['k1_reference_length']:.3f} m "
          f"({config.coefficients.k1_convention})")
    print(f"written to {out}")
    return 0
