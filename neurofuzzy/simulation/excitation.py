"""Identification inputs on the control surfaces: doublets and 3-2-1-1 sequences.

Flight-test practice for parameter identification (Klein & Morelli, "Aircraft System
Identification", AIAA 2006, ch. 9; Jategaonkar, "Flight Vehicle System Identification", AIAA
2006, sec. 2.5): short square-wave sequences on one surface at a time, separated in time, so that
the states they excite (alpha and q from the elevator, p and phi from the ailerons, beta and r
from the rudder) and the surfaces themselves vary independently of each other and of the
pilot's or autopilot's own activity. In a steady crab or decrab sideslip and rudder move
together, and the yaw stiffness and rudder power cannot be told apart; a rudder doublet with the
crab held separates them.

Shapes, in units of the pulse length Delta (``pulse_s``), amplitude A:

- ``doublet``: +A for Delta, -A for Delta (main period 2 Delta);
- ``3211``: +A for 3 Delta, -A for 2 Delta, +A for Delta, -A for Delta (periods 2-6 Delta,
  a broader band than the doublet for the same length of flight).

The inputs are flown with the pilot's or autopilot's loops engaged (closed loop): the loop on
the same axis partly answers an input (the pitch loop moves the elevator with q and theta), so
surface and states stay somewhat correlated (Klein & Morelli ch. 9 on closed-loop data). Holding
that axis's loop open during an input would decorrelate them, but at low height in turbulence a
held roll axis let the bank diverge in a trial here, so it is not offered.

The square wave is the pilot's (or test box's) intent: the surface command then passes through
the pilot model's command lag and rate limit, which round its edges as a pilot's hand and the
actuators do. Each input starts when the CG descends through ``start_height_ft`` in the coupled
approach (none below the autopilot disconnect); the scenario places them so that they do not
overlap (about 12 ft of height per second on a 3-degree path at 140 kt).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Excitation", "excitation_shape", "SHAPES", "SURFACES"]

SURFACES = ("elevator", "aileron", "rudder")
# (sign, length in pulses) of the consecutive pulses of each shape
SHAPES = {
    "doublet": ((1.0, 1), (-1.0, 1)),
    "3211": ((1.0, 3), (-1.0, 2), (1.0, 1), (-1.0, 1)),
}


@dataclass(frozen=True)
class Excitation:
    """One input (module docstring): ``shape`` on ``surface`` with ``amplitude_deg`` and pulse
    length ``pulse_s``, starting when the CG descends through ``start_height_ft``."""

    surface: str
    start_height_ft: float
    amplitude_deg: float = 1.0
    pulse_s: float = 1.5
    shape: str = "doublet"

    def __post_init__(self):
        if self.surface not in SURFACES:
            raise ValueError(f'Invalid excitation surface "{self.surface}". Must be one of {list(SURFACES)}')
        if self.shape not in SHAPES:
            raise ValueError(f'Invalid excitation shape "{self.shape}". Must be one of {list(SHAPES)}')
        if not self.pulse_s > 0:
            raise ValueError(f"excitation pulse_s must be positive, got {self.pulse_s!r}")

    @property
    def duration_s(self) -> float:
        """Length of the whole sequence [s]."""
        return self.pulse_s * sum(n for _, n in SHAPES[self.shape])


def excitation_shape(shape: str, age: float, pulse_s: float) -> float:
    """The unit square wave of ``shape`` at ``age`` [s] after its start: +1, -1, or 0 outside."""
    if age < 0.0:
        return 0.0
    end = 0.0
    for sign, n in SHAPES[shape]:
        end += n * pulse_s
        if age < end:
            return sign
    return 0.0
