# The project's own FDR file format (written by neurofuzzy.flight.write_fdr from record()).
# Layout as decoded recordings: one time column on the 8-Hz grid of the fastest channel (a_N),
# each channel NaN between its own samples. Recorder units; read_fdr converts to SI.
name: neurofuzzy
description: >-
  Emulated recorder of the paper's jet transport (section II): a_x, a_y, theta, phi, controls
  4 Hz; a_N 8 Hz; psi, ground speed, drift, vertical speed, alpha (vane), CAS, stabilizer, flap,
  radio/pressure altitude, SAT, GPS 1 Hz; N1, N2 and the recorder's own wind every 4 s;
  weight on wheels 4 Hz. Heading is true (no magnetic variation applied).
# No aircraft_type, runway or touchdown here: the first line of each file (write_fdr) carries the
# simulated flight's aircraft_type, runway_heading, field_elevation and touchdown_time.
time: {column: t_s, unit: s}
magnetic_variation_deg: 0.0
channels:
  a_x: {column: a_x_g, unit: g}
  a_y: {column: a_y_g, unit: g}
  a_N: {column: a_N_g, unit: g}
  theta: {column: theta_deg, unit: deg}
  phi: {column: phi_deg, unit: deg}
  psi: {column: psi_deg, unit: deg}
  V_G: {column: V_G_kt, unit: kt}
  drift: {column: drift_deg, unit: deg}
  hdot: {column: hdot_fpm, unit: ft/min}          # vertical speed, up positive
  alpha: {column: alpha_deg, unit: deg}
  V_a: {column: V_cas_kt, unit: kt, airspeed: cas}  # computed airspeed, TAS formed with h_p, T_s
  de: {column: de_deg, unit: deg}
  da: {column: da_deg, unit: deg}
  dr: {column: dr_deg, unit: deg}
  ds: {column: ds_deg, unit: deg}
  df: {column: df_deg, unit: deg}
  N1_1: {column: N1_1_pct, unit: "%"}
  N1_2: {column: N1_2_pct, unit: "%"}
  N2_1: {column: N2_1_pct, unit: "%"}
  N2_2: {column: N2_2_pct, unit: "%"}
  wind_speed: {column: wind_speed_kt, unit: kt}
  wind_from: {column: wind_from_deg, unit: deg}   # true, direction the wind blows FROM
  h_radio: {column: h_radio_ft, unit: ft}
  lat: {column: lat_deg, unit: deg}
  lon: {column: lon_deg, unit: deg}
  h_p: {column: h_p_ft, unit: ft}
  T_s: {column: T_s_degC, unit: degC}
  wow: {column: wow, unit: "-"}
