# The crosswind decrab landing that flies through the phenomena of the 737-phenomena aircraft
# (configs/aircraft/737-phenomena.yaml): a gusty wind veering and falling on short final, like
# the paper's (Table 2: the head wind falls and the crosswind grows toward touchdown), scaled to
# a crosswind of 16-20 kt that the project's pilot can decrab with its rudder and bank limits.
#
# Only the pilot's own inputs move the aircraft: no identification doublets. The pilot decrabs
# from 150 ft (a wing-low final: rudder to the runway heading, into-wind bank up to 8 deg), so the
# aircraft sideslips 5-8 deg from h/b about 1.6 down to touchdown: large sideslip both out of
# and in ground effect (h/b < 0.5), which separates the sideslip terms from the ground terms.
# The wind veers from 020 to 355 deg and falls from 30 to 24 kt between 2.5 km out and the
# threshold (head wind 25 -> 15 kt, crosswind from the left 16 -> 19 kt), with translational
# Dryden turbulence and lateral 1-cos gusts that move the sideslip at 1-3 deg/s (the beta-dot
# terms) and excite the yaw rate (the Cnr band).
# bench/phenomena.py flies it with the 737-phenomena (phenomena_crosswind.yaml) and with the
# linear 737 (phenomena_crosswind_737.yaml: the same flight with aircraft/737.yaml).
name: phenomena_crosswind
description: Gusty veering crosswind decrab landing (16-20 kt crosswind, wing-low from 150 ft) of the 737-phenomena; pilot inputs only.
aircraft: aircraft/737-phenomena.yaml
seed: 5
runway:
  heading_deg: 53.0
  threshold_lat_deg: 22.3
  threshold_lon_deg: 113.9
  elevation_ft: 0.0
approach:
  start_height_ft: 800.0
  glide_path_deg: 3.0
  aim_point_m: 300.0
  airspeed_kt: 145.0
  flaps_deg: 30.0
  rollout_s: 5.0
wind:
  coordinate: distance
  schedule:
    # {at: x [m], from_deg, speed_kt}
    - {at: -5000.0, from_deg: 20.0, speed_kt: 30.0}
    - {at: -2500.0, from_deg: 20.0, speed_kt: 30.0}
    - {at: -1500.0, from_deg: 12.0, speed_kt: 28.0}
    - {at: -700.0, from_deg: 3.0, speed_kt: 26.0}
    - {at: 0.0, from_deg: 355.0, speed_kt: 24.0}
    - {at: 800.0, from_deg: 350.0, speed_kt: 25.0}
  gusts:
    - {start_m: -2400.0, length_m: 250.0, amplitude_kt: 5.0, axis: lateral}
    - {start_m: -1600.0, length_m: 200.0, amplitude_kt: -5.0, axis: lateral}
    - {start_m: -900.0, length_m: 200.0, amplitude_kt: 5.0, axis: lateral}
    - {start_m: -400.0, length_m: 150.0, amplitude_kt: -4.0, axis: lateral}
  turbulence:
    wind_20ft_kt: 15.0
pilot:
  disconnect_height_ft: 70.0
  flare_height_ft: 40.0
  decrab_height_ft: 150.0
  decrab_rudder_limit_deg: 15.0
  decrab_bank_limit_deg: 8.0
derivatives:
  interval_s: 0.5
recorder: {}
