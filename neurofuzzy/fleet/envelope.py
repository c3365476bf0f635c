"""The fleet envelope: each derivative's normal value by flight condition, per aircraft type, and
each flight's deviations from it.

What the paper does by hand (comparing the event flight's derivatives with the airplane's normal
characteristics), over a fleet:

1. every flight's derivatives along its path (:mod:`neurofuzzy.fleet.tasks`, ``analyse``) are
   binned by condition: alpha, beta [deg] and h/b; a flight's value in a bin is the median of its
   rows there (at least ``min_rows`` of them);
2. per aircraft type, derivative and bin, over the *normal* flights (by default those without a
   windshear exceedance) that have a value there (at least ``min_flights``): the median of their
   values and a band median +- ``k_sigma`` robust sigmas (sigma = 1.4826 MAD, the normal
   distribution's standard deviation for a MAD), at least +- ``min_relative_width`` |median|
   wide (a fleet of near-identical flights would otherwise have a band of zero width);
3. every flight's value in every bin with an envelope is compared with it: ``deviation`` (value -
   median), ``z`` (deviation over the band's sigma) and ``outside`` (beyond the band).

Median and MAD resist the outliers they are meant to find: one flight in eight with a value far
off moves the median by at most one flight's rank and is flagged against the others. With fewer
than ``min_flights`` normal flights in a bin there is no envelope there (no verdict, not a pass).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from neurofuzzy.flight.units import DEG_PER_RAD

__all__ = ["EnvelopeConfig", "FleetEnvelope", "fleet_envelope", "BIN_COLUMNS"]

#: The bin columns of every envelope table: lower and upper edge of each condition.
BIN_COLUMNS = ("alpha_lo_deg", "alpha_hi_deg", "beta_lo_deg", "beta_hi_deg", "h_b_lo", "h_b_hi")
_MAD_TO_SIGMA = 1.4826  # 1 / Phi^-1(3/4): MAD of a normal distribution -> its standard deviation
_CONDITIONS = ("t", "alpha", "beta", "h_b")


@dataclass(frozen=True)
class EnvelopeConfig:
    """Bins and band of the fleet envelope (module docstring). Bin edges increase; a row outside
    the outer edges is in no bin."""

    alpha_bins_deg: tuple[float, ...] = (-4.0, 0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 14.0)
    beta_bins_deg: tuple[float, ...] = (-20.0, -6.0, -2.0, 2.0, 6.0, 20.0)
    h_b_bins: tuple[float, ...] = (0.0, 0.25, 0.5, 1.0, 2.0, 1.0e3)
    k_sigma: float = 3.0
    min_relative_width: float = 0.05
    min_flights: int = 3
    min_rows: int = 5

    def __post_init__(self):
        for name in ("alpha_bins_deg", "beta_bins_deg", "h_b_bins"):
            edges = getattr(self, name)
            if len(edges) < 2 or any(not b > a for a, b in zip(edges, edges[1:])):
                raise ValueError(f"EnvelopeConfig.{name}: expected at least 2 increasing edges, got {list(edges)}")
        if not self.k_sigma > 0:
            raise ValueError(f"EnvelopeConfig.k_sigma: expected a positive number, got {self.k_sigma!r}")
        if not self.min_relative_width >= 0:
            raise ValueError(f"EnvelopeConfig.min_relative_width: expected >= 0, got {self.min_relative_width!r}")
        for name in ("min_flights", "min_rows"):
            if not getattr(self, name) >= 1:
                raise ValueError(f"EnvelopeConfig.{name}: expected at least 1, got {getattr(self, name)!r}")


@dataclass
class FleetEnvelope:
    """What :func:`fleet_envelope` found.

    ``values``: one row per flight, derivative and bin (``flight``, ``aircraft``, ``derivative``,
    :data:`BIN_COLUMNS`, ``rows``, ``value``); ``envelope``: per aircraft, derivative and bin,
    ``n_flights``, ``median``, ``sigma``, ``low``, ``high``; ``deviations``: ``values`` where
    there is an envelope, with ``median``, ``low``, ``high``, ``deviation``, ``z``, ``outside``;
    ``flights``: per flight ``compared`` (bins), ``outside``, ``max_abs_z`` and ``worst``
    (``derivative at alpha a..b deg, beta c..d deg, h/b e..f``). Derivatives per rad.
    """

    values: pd.DataFrame
    envelope: pd.DataFrame
    deviations: pd.DataFrame
    flights: pd.DataFrame


def _edges_label(row) -> str:
    return (f"alpha {row.alpha_lo_deg:g}..{row.alpha_hi_deg:g} deg, beta {row.beta_lo_deg:g}..{row.beta_hi_deg:g} "
            f"deg, h/b {row.h_b_lo:g}..{row.h_b_hi:g}")


def _bin(values: np.ndarray, edges: tuple[float, ...]) -> np.ndarray:
    """Index of the bin of each value (``-1``: outside the edges); a bin holds [lo, hi)."""
    index = np.searchsorted(np.asarray(edges), values, side="right") - 1
    index[(index < 0) | (index >= len(edges) - 1) | ~np.isfinite(values)] = -1
    return index


def _flight_values(flight: str, aircraft: str, table: pd.DataFrame, config: EnvelopeConfig) -> pd.DataFrame:
    missing = [c for c in _CONDITIONS[1:] if c not in table.columns]
    if missing:
        raise ValueError(f"fleet_envelope: flight {flight}: derivative table has no column(s) {missing}")
    names = [c for c in table.columns if c not in _CONDITIONS]
    ia = _bin(table["alpha"].to_numpy(float) * DEG_PER_RAD, config.alpha_bins_deg)
    ib = _bin(table["beta"].to_numpy(float) * DEG_PER_RAD, config.beta_bins_deg)
    ih = _bin(table["h_b"].to_numpy(float), config.h_b_bins)
    keep = (ia >= 0) & (ib >= 0) & (ih >= 0)
    frame = table.loc[keep, names].assign(_a=ia[keep], _b=ib[keep], _h=ih[keep])
    long = frame.melt(id_vars=["_a", "_b", "_h"], var_name="derivative", value_name="v").dropna(subset=["v"])
    grouped = long.groupby(["derivative", "_a", "_b", "_h"])["v"].agg(["median", "size"]).reset_index()
    grouped = grouped[grouped["size"] >= config.min_rows]
    a, b, h = (np.asarray(e, dtype=float) for e in (config.alpha_bins_deg, config.beta_bins_deg, config.h_b_bins))
    return pd.DataFrame({
        "flight": flight, "aircraft": aircraft, "derivative": grouped["derivative"].to_numpy(),
        "alpha_lo_deg": a[grouped["_a"]], "alpha_hi_deg": a[grouped["_a"] + 1],
        "beta_lo_deg": b[grouped["_b"]], "beta_hi_deg": b[grouped["_b"] + 1],
        "h_b_lo": h[grouped["_h"]], "h_b_hi": h[grouped["_h"] + 1],
        "rows": grouped["size"].to_numpy(), "value": grouped["median"].to_numpy(),
    })


def fleet_envelope(derivatives: Mapping[str, pd.DataFrame], aircraft: Mapping[str, str],
                   normal: Iterable[str] | None = None, config: EnvelopeConfig | None = None) -> FleetEnvelope:
    """The fleet envelope of the flights' derivatives and each flight's deviations from it.

    Args:
        derivatives: flight -> its derivatives along the path ``(N, 4 + n_derivatives)``:
            ``t``, ``alpha``, ``beta`` [rad], ``h_b``, then one column per derivative [per rad].
        aircraft: flight -> aircraft type (the envelope is per type).
        normal: the flights the envelope is made of (default: all of ``derivatives``).
        config: bins and band.

    Raises:
        ValueError: a flight without its aircraft type, or a table without the condition columns.
    """
    config = config or EnvelopeConfig()
    missing = sorted(set(derivatives) - set(aircraft))
    if missing:
        raise ValueError(f"fleet_envelope: no aircraft type for flight(s) {missing}")
    normal = set(derivatives) if normal is None else set(normal)
    parts = [_flight_values(f, str(aircraft[f]), t, config) for f, t in sorted(derivatives.items())]
    values = (pd.concat(parts, ignore_index=True) if parts else
              pd.DataFrame(columns=["flight", "aircraft", "derivative", *BIN_COLUMNS, "rows", "value"]))
    keys = ["aircraft", "derivative", *BIN_COLUMNS]

    def summarise(group: pd.DataFrame) -> pd.Series:
        v = group["value"].to_numpy(float)
        median = float(np.median(v))
        sigma = _MAD_TO_SIGMA * float(np.median(np.abs(v - median)))
        # band: k robust sigmas, at least the relative floor
        half = max(config.k_sigma * sigma, config.min_relative_width * abs(median))
        return pd.Series({"n_flights": len(v), "median": median, "sigma": half / config.k_sigma,
                          "low": median - half, "high": median + half})

    base = values[values["flight"].isin(normal)]
    if len(base):
        envelope = base.groupby(keys, sort=True)[["value"]].apply(summarise).reset_index()
        envelope = envelope[envelope["n_flights"] >= config.min_flights].reset_index(drop=True)
        envelope["n_flights"] = envelope["n_flights"].astype(int)
    else:
        envelope = pd.DataFrame(columns=[*keys, "n_flights", "median", "sigma", "low", "high"])
    deviations = values.merge(envelope[[*keys, "median", "sigma", "low", "high"]], on=keys, how="inner")
    deviations["deviation"] = deviations["value"] - deviations["median"]
    with np.errstate(divide="ignore", invalid="ignore"):
        deviations["z"] = deviations["deviation"] / deviations["sigma"]
    deviations["outside"] = (deviations["value"] < deviations["low"]) | (deviations["value"] > deviations["high"])
    deviations = deviations.sort_values(["flight", "derivative", *BIN_COLUMNS]).reset_index(drop=True)
    summary = []
    for flight in sorted(derivatives):
        mine = deviations[deviations["flight"] == flight]
        worst = mine.loc[mine["z"].abs().idxmax()] if len(mine) and mine["z"].abs().notna().any() else None
        summary.append({
            "flight": flight, "aircraft": str(aircraft[flight]), "normal": flight in normal,
            "compared": len(mine), "outside": int(mine["outside"].sum()),
            "max_abs_z": math.nan if worst is None else float(abs(worst["z"])),
            "worst": "" if worst is None else f"{worst['derivative']} at {_edges_label(worst)}",
        })
    return FleetEnvelope(values, envelope, deviations, pd.DataFrame(summary))
