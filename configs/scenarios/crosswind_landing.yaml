# Flight-test scenario: gusty typhoon crosswind landing on runway 053, after the paper's Table 2,
# flown with identification inputs (the default job flies a natural flight, natural:0, instead).
#
# The mean wind is scheduled against the distance x from the runway threshold along the landing
# direction (m, negative before the threshold), not against time: touchdown time is not known
# before the flight, distance keeps advancing through flare and rollout. The points were placed
# where this scenario's flight is at the times of Table 2 (t0 = touchdown, about x = +300 m):
# FROM 008 deg at 55 kt a minute before touchdown, the head wind falling to about 27 kt four
# seconds before, then veering to 343 deg at 46 kt just after touchdown (full Table 2 values,
# not scaled). Directions are true, FROM; between points the direction takes the shorter arc.
# Moderate translational Dryden turbulence and two lateral 1-cos gusts on short final.
# Identification inputs (flight-test practice, see neurofuzzy/flight/excitation.py): doublets and
# 3-2-1-1 sequences of modest amplitude on the elevator (2 deg), ailerons (3 deg) and rudder
# (3 deg), one surface at a time, between 1400 and 380 ft, each followed by about 10 s of quiet
# flight and all well above the decrab (40 ft); pulse lengths 1-2 s, so their periods (2-6 s)
# lie well inside what the 4 Hz record resolves. They separate alpha, beta, p, q, r and the
# surfaces from each other and from the wind-driven motion (in a steady crab/decrab, sideslip
# and rudder move together). Set `pilot.excitation: []` for a flight without them. The elevator
# amplitude was raised from 1 to 2 deg because with 1 deg the pipeline's own identifiability
# verdict for Cma was "band too wide" (ensemble spread); the inputs are flown with the loops
# engaged (closed loop), so the pitch loop partly answers them (see excitation.py).
# The pilot: autothrottle with a gust-filtered speed and rate-limited levers (autothrottle.py),
# surface commands through a 0.1 s lag and rate limits (pilot.py); the defaults are used.
# Approach speed 150 kt: about Vref + 20 kt, the largest wind additive of the Boeing rule, for
# this gusty wind that falls by some 25 kt in the last minute (with 145 kt and the slow,
# realistic autothrottle, several turbulence seeds landed at 9-11 ft/s).
name: crosswind_landing
description: Paper Table 2 wind (falling head wind, crosswind jump at touchdown), turbulence, identification inputs.
seed: 2
runway:
  heading_deg: 53.0
  threshold_lat_deg: 22.3
  threshold_lon_deg: 113.9
  elevation_ft: 0.0
approach:
  start_height_ft: 1500.0
  glide_path_deg: 3.0
  aim_point_m: 300.0
  airspeed_kt: 150.0  # Vref + wind additive (Boeing: half the steady head wind + the gust, at most 20 kt)
  flaps_deg: 30.0
  rollout_s: 10.0
wind:
  coordinate: distance
  schedule:
    # {at: x [m], from_deg, speed_kt}   (time before touchdown in the comment)
    - {at: -3200.0, from_deg: 8.5, speed_kt: 54.2}    # t0 - 60 s
    - {at: -2080.0, from_deg: 7.3, speed_kt: 51.1}    # t0 - 40 s
    - {at: -915.0, from_deg: 3.1, speed_kt: 44.8}     # t0 - 20 s
    - {at: -190.0, from_deg: 3.9, speed_kt: 37.9}      # t0 - 8 s
    - {at: -125.0, from_deg: 4.6, speed_kt: 34.9}      # t0 - 7 s
    - {at: -65.0, from_deg: 6.0, speed_kt: 32.0}       # t0 - 6 s
    - {at: -5.0, from_deg: 7.5, speed_kt: 29.4}       # t0 - 5 s
    - {at: 60.0, from_deg: 8.5, speed_kt: 27.3}      # t0 - 4 s
    - {at: 120.0, from_deg: 8.4, speed_kt: 26.8}      # t0 - 3 s
    - {at: 180.0, from_deg: 6.5, speed_kt: 27.9}      # t0 - 2 s
    - {at: 245.0, from_deg: 2.0, speed_kt: 31.1}      # t0 - 1 s
    - {at: 305.0, from_deg: 354.5, speed_kt: 36.8}    # t0
    - {at: 365.0, from_deg: 343.1, speed_kt: 46.0}    # t0 + 1 s
    - {at: 585.0, from_deg: 335.0, speed_kt: 41.5}    # t0 + 5 s
  gusts:
    - {start_m: -1500.0, length_m: 300.0, amplitude_kt: 6.0, axis: lateral}
    - {start_m: -600.0, length_m: 200.0, amplitude_kt: -5.0, axis: lateral}
    - {start_m: -2200.0, length_m: 250.0, amplitude_kt: 4.0, axis: vertical}
  turbulence:
    wind_20ft_kt: 20.0
pilot:
  disconnect_height_ft: 70.0
  flare_height_ft: 45.0
  decrab_height_ft: 40.0
  decrab_rudder_limit_deg: 15.0
  decrab_bank_limit_deg: 5.0
  excitation:
    # {surface, shape (doublet | 3211), start_height_ft (CG), amplitude_deg, pulse_s}
    - {surface: elevator, shape: "3211", start_height_ft: 1400.0, amplitude_deg: 2.0, pulse_s: 1.0}
    - {surface: rudder, shape: doublet, start_height_ft: 1250.0, amplitude_deg: 3.0, pulse_s: 2.0}
    - {surface: aileron, shape: doublet, start_height_ft: 1130.0, amplitude_deg: 3.0, pulse_s: 1.5}
    - {surface: elevator, shape: doublet, start_height_ft: 1010.0, amplitude_deg: 2.0, pulse_s: 1.5}
    - {surface: rudder, shape: "3211", start_height_ft: 890.0, amplitude_deg: 3.0, pulse_s: 1.0}
    - {surface: aileron, shape: "3211", start_height_ft: 750.0, amplitude_deg: 3.0, pulse_s: 1.0}
    - {surface: elevator, shape: "3211", start_height_ft: 610.0, amplitude_deg: 2.0, pulse_s: 1.0}
    - {surface: rudder, shape: doublet, start_height_ft: 480.0, amplitude_deg: 3.0, pulse_s: 2.0}
    - {surface: aileron, shape: doublet, start_height_ft: 380.0, amplitude_deg: 3.0, pulse_s: 1.5}
derivatives:
  interval_s: 1.0
recorder: {}
