# phenomena_crosswind.yaml (the same wind, pilot and seed) flown with the linear JSBSim 737:
# the control case of bench/phenomena.py, where the analysis must find no phenomenon.
name: phenomena_crosswind_737
description: The flight of phenomena_crosswind.yaml with the linear JSBSim 737 (no added terms); pilot inputs only.
aircraft: aircraft/737.yaml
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
