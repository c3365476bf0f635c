# Mapping of the re-decoded A330 ARINC 717 sample, shared/data/a330-climb/a330_climb_fdr.csv
# (channel list, rates, LSBs and cross-checks: shared/data/a330-climb/CHANNELS.md).
name: a330
aircraft_type: A330   # the frame's "A/C Type=A330" (CHANNELS.md); checked against the aircraft config
description: >-
  A330 DAR frame 010888 (512 wps, 4-s frames), airborne climb, 292 s. Time on the 1/8-s grid.
# HEAD is label 314 "TRUE OR MAG"; CHANNELS.md measures it -2.1 deg (mean, sd 0.37) from the
# IRS-velocity track minus drift, i.e. a magnetic heading. True = magnetic + variation (east
# positive), so the magnetic variation used here is -2.1 deg (2.1 deg W).
magnetic_variation_deg: -2.1
time: {column: t_s, unit: s}
channels:
  a_x: {column: LONG, unit: g}                 # 4 Hz, +forward
  a_y: {column: LATG, unit: g}                 # 4 Hz, +right (CHANNELS.md cross-check)
  a_N: {column: VRTG, unit: g}                 # 8 Hz, +up, 1 g in level flight
  theta: {column: PITCH, unit: deg}            # 4 Hz
  phi: {column: ROLL, unit: deg}               # 2 Hz, +right wing down
  psi: {column: HEAD, unit: deg, heading: magnetic}  # 1 Hz
  V_G: {column: GS, unit: kt}                  # 1 Hz
  drift: {column: DRIFT, unit: deg}            # 1 Hz, track minus heading, +right
  hdot: {column: IVVR, unit: ft/min}           # 1 Hz, vertical speed, +up
  # alpha: mean of the two corrected vanes (1 Hz each, 0.5 s apart; AOAR interpolated to AOAL)
  alpha: {columns: [AOAL, AOAR], combine: mean, unit: deg}
  # IAS is label 206 "COMPUTED AIRSPEED" (CAS); TAS from CAS with SATR and ALT_STD (ISA)
  V_a: {column: IAS, unit: kt, airspeed: cas}
  de: {columns: [ELEVL, ELEVR], combine: mean, unit: deg}   # 2 Hz each
  # aileron: (left - right)/2 of the inboard pair, surfaces positive trailing edge down, so
  # positive da = left down / right up = rolling moment to the right; the symmetric part
  # (droop with flaps) cancels.
  da: {columns: [AIL_INBL, AIL_INBR], combine: half_difference, unit: deg}
  dr: {column: RUDD, unit: deg}                # 2 Hz
  ds: {column: STAB, unit: deg}                # 1 Hz
  df: {column: FLAP, unit: deg}                # 0.5 Hz
  N1_1: {column: N11, unit: "%"}
  N1_2: {column: N12, unit: "%"}
  N2_1: {column: N21, unit: "%"}
  N2_2: {column: N22, unit: "%"}
  wind_speed: {column: WIN_SPDR, unit: kt}     # 1 Hz, recorded wind
  wind_from: {column: WIN_DIR_R, unit: deg}    # 1 Hz, true, blowing FROM
  h_radio: {column: RALT1, unit: ft}           # 0.5 Hz, NaN after the 4096-ft wrap at ~38 s
  lat: {column: LATPGPS, unit: deg}            # 1 Hz
  lon: {column: LONGPGPS, unit: deg}           # 1 Hz
  h_p: {column: ALT_STD, unit: ft}             # 1 Hz, standard (1013.25 hPa)
  T_s: {column: SATR, unit: degC}              # 1 Hz
  mach: {column: MACHR, unit: Mach}            # 1 Hz
  V_N: {column: NS_SPDR, unit: kt}             # 1 Hz, IRS, x2 corrected in the CSV
  V_E: {column: EW_SPDR, unit: kt}             # 1 Hz
