"""Autothrottle of a jet transport in speed mode, with the flare retard.

The thrust-lever command (0 = idle, 1 = full forward) is moved at a limited rate, as the servo
of a real autothrottle moves the levers; the speed it holds is a gust-filtered airspeed:

1. Speed filter (complementary; the "gust compensation" of transport autothrottles): the
   airspeed is split into the inertial speed along the runway V_g, which passes unfiltered, and
   the wind part V_cas - V_g, which is low-passed with the time constant tau_w:
       V_f = V_g + W_f,   dW_f/dt = ((V_cas - V_g) - W_f) / tau_w.
   A gust changes V_cas at once but moves V_f only through tau_w; a real loss of speed (the
   inertial part, e.g. a falling head wind that has started to decelerate the aircraft) passes.
2. Speed law, PI in velocity (incremental) form on e = V_c - V_f:
       dT/dt = K_V de/dt + K_I e,
   so that the lever rate, not the lever position, is what the law commands. Limited to
   |dT/dt| <= the lever rate limit, and the lever to [0, 1]: a velocity-form law cannot wind up
   at a stop or against the rate limit.
3. Retard: below the retard height the levers go to idle at the retard rate (RETARD mode; the
   Boeing FCOMs retard at about 25-27 ft radio altitude in a manual or automatic landing).

Representative values (the JSBSim 737 has no autothrottle; no manufacturer figure is public in
this project): about 40 deg of thrust-lever travel from idle to full forward, an autothrottle
servo rate limit of 2-3 deg/s in speed mode (here 0.06 of full travel per second, 2.4 deg/s)
and a faster retard of about 10 deg/s (0.25/s: idle from an approach setting in about 2 s), and
a gust filter of a few seconds. Units: SI (m/s), seconds, lever fraction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Autothrottle", "AutothrottleConfig"]


@dataclass(frozen=True)
class AutothrottleConfig:
    """The ``pilot.autothrottle:`` section of a scenario (module docstring for the law)."""

    speed_gain: float = 0.06  # K_V: lever per m/s of filtered speed error (velocity form)
    speed_integral_gain: float = 0.01  # K_I: lever per s per m/s of filtered speed error
    gust_filter_s: float = 4.0  # tau_w of the complementary speed filter
    lever_rate_per_s: float = 0.06  # speed-mode lever rate limit, full travel per s (~2.4 deg/s)
    retard_rate_per_s: float = 0.25  # retard rate to idle, full travel per s (~10 deg/s)

    def __post_init__(self):
        for name in ("gust_filter_s", "lever_rate_per_s", "retard_rate_per_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"pilot.autothrottle.{name} must be positive, got {getattr(self, name)!r}")
        for name in ("speed_gain", "speed_integral_gain"):
            if getattr(self, name) < 0:
                raise ValueError(f"pilot.autothrottle.{name} must be >= 0, got {getattr(self, name)!r}")


class Autothrottle:
    """Stateful autothrottle: :meth:`step` once per pilot update.

    Args:
        config: gains, filter and rate limits.
        speed: commanded calibrated airspeed V_c [m/s].
        lever: the trimmed lever position at the start [0..1].
    """

    def __init__(self, config: AutothrottleConfig, *, speed: float, lever: float):
        self.config = config
        self.speed = speed
        self.lever = lever
        self._wind = None  # W_f, set from the first sample
        self._error = None

    def step(self, dt: float, *, V_cas: float, V_ground: float, retard: bool) -> float:
        """Advance by ``dt`` [s] with the airspeed ``V_cas`` and the inertial speed ``V_ground``
        along the runway [m/s]; ``retard`` selects the retard to idle. Returns the lever [0..1]."""
        c = self.config
        if retard:
            self.lever = max(0.0, self.lever - c.retard_rate_per_s * dt)
            return self.lever
        if self._wind is None:
            self._wind = V_cas - V_ground
        # dW_f/dt = ((V_cas - V_g) - W_f) / tau_w   (exact discretisation of the lag over dt)
        self._wind += ((V_cas - V_ground) - self._wind) * (1.0 - math.exp(-dt / c.gust_filter_s))
        error = self.speed - (V_ground + self._wind)
        d_error = 0.0 if self._error is None else error - self._error
        self._error = error
        # dT = K_V de + K_I e dt, within the rate limit, lever within [0, 1]
        rate_step = c.lever_rate_per_s * dt
        step = min(rate_step, max(-rate_step, c.speed_gain * d_error + c.speed_integral_gain * error * dt))
        self.lever = min(1.0, max(0.0, self.lever + step))
        return self.lever

