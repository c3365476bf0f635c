# JSBSim 1.3.3 Boeing 787-8 (aircraft/787-8/787-8.xml, engine/trent_1000.xml; FlightGear's FDM,
# authors in the model's header), default fuel and payload load (3 x tanks 15,000/15,000/30,000 kg,
# the pointmass crew, cabin and cargo). SI units, body axes (x forward, y right, z down) from the
# CG. Every number is the model's own: geometry and tables from the XML, mass, CG and inertia as
# JSBSim reports them with that load (inertia/*, fuel frozen); tests/test_aircraft.py checks them
# against JSBSim. The model is not the real airliner (its mean chord is 11.9 m against about 7.4 m,
# its inertia comes from a YASim solver): what processing a simulated 787-8 flight needs is the
# model's values.
name: JSBSim Boeing 787-8
type: 787-8            # checked against a mapping's aircraft_type (docs/aircraft-config.md)
jsbsim_model: 787-8
reference:
  S: 325.327717        # m^2   (3501.7984 ft^2)
  b: 58.5216           # m     (192 ft)
  cbar: 11.868912      # m     (38.94 ft)
mass: 190521.2         # kg    (420,027 lb: 239,200 empty + 48,550 crew, cabin and cargo + 132,277 fuel)
# Inertia tensor about the CG [kg m^2] (the model's: Izz exceeds Ixx + Iyy, which no real body
# does, and Ixx > Iyy, unlike an airliner; the simulated flight has them). JSBSim's inertia/ixz-slugs_ft2 = -49,488 enters its tensor
# as +J13, so the textbook product of inertia Ixz (J13 = -Ixz) is +49,488 slug ft^2.
inertia:
  Ixx: 12212639.7      # 9,007,580.8 slug ft^2
  Iyy: 10079858.0      # 7,434,521.7
  Izz: 32807111.7      # 24,197,283.8
  Ixz: 67097.25        # textbook Ixz (JSBSim J13 = -49,488.4 slug ft^2)
# CG in JSBSim's structural frame (x aft, y right, z up) [m]: x=-13.819, y=0, z=15.562 in
# (inertia/cg-x-in, cg-z-in with that load; the empty CG is x=-16, z=22.6 in).
cg_structural: [-0.35100, 0.0, 0.39526]
# JSBSim's accelerations/N* are at the CG.
accelerometer_position: [0.0, 0.0, 0.0]
# Aerodynamic reference point (AERORP at the structural origin) relative to the CG, body axes [m];
# JSBSim's aero/h_b-mac-ft is the height of this point above the ground over the span.
aero_reference_point: [-0.35100, 0.0, 0.39526]
# CG height above the ground with the main gear on the ground, wings level, zero pitch [m]
# (main-gear contact points at z = -153.632 in; gear compression not included).
gear_height: 4.29753
# The radio height's point: midpoint of the main-gear contact points (x=77.106, y=+-193.6,
# z=-153.632 in), body axes from the CG [m]; 4.0 m below the CG at 5 deg pitch (see 737.yaml).
radio_altimeter: [-2.30949, 0.0, 4.29753]
# The model's flap runs 0..35 deg (fcs/flap-pos-deg) and fcs/flap-pos-norm = deg / 35: the table
# of a normalised flap channel. (The airliner's detents are 1, 5, 15, 17, 18, 20, 25, 30.)
flap_table: {0.0: 0.0, 1.0: 35.0}
engines:
  # Thrust along body x (orient 0, 0, 0); positions relative to the CG, body axes [m]
  # (structural x=-211.921, y=-+383.157, z=-31.291 in; engine[0] is the left one).
  - name: left
    position: [5.03179, -9.73219, 1.19007]
  - name: right
    position: [5.03179, 9.73219, 1.19007]
# Thrust of one engine: JSBSim FGTurbine with engine/trent_1000.xml,
# T = (1 - bleed) max_thrust [Idle + (1 - Idle) Mil N2n^2], N2n = (N2 - idle_n2) / (max_n2 - idle_n2);
# IdleThrust and MilThrust tables of Mach (rows) and density altitude (columns, JSBSim's
# -10000 ... 60000 ft in m).
thrust_model:
  type: jsbsim_turbine
  max_thrust: 295806.737   # N (<milthrust> 66500 lbf)
  bleed: 0.04
  idle_n1: 30.0            # %
  idle_n2: 60.0
  max_n1: 100.0
  max_n2: 100.0
  density_altitude: [-3048.0, 0.0, 3048.0, 6096.0, 9144.0, 12192.0, 15240.0, 18288.0]   # m
  idle_thrust:             # IdleThrust, fraction of max_thrust
    mach: [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    table:
      - [0.0430, 0.0488, 0.0528, 0.0694, 0.0899, 0.1183, 0.1467, 0.0]
      - [0.0500, 0.0501, 0.0335, 0.0544, 0.0797, 0.1049, 0.1342, 0.0]
      - [0.0040, 0.0047, 0.0020, 0.0272, 0.0595, 0.0891, 0.1203, 0.0]
      - [0.0,    0.0,    0.0,    0.0,    0.0276, 0.0718, 0.1073, 0.0]
      - [0.0,    0.0,    0.0,    0.0,    0.0474, 0.0868, 0.0900, 0.0]
      - [0.0,    0.0,    0.0,    0.0,    0.0,    0.0552, 0.0800, 0.0]
  mil_thrust:              # MilThrust, fraction of the thrust above idle
    mach: [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4]
    table:
      - [1.2600, 1.0000, 0.7400, 0.5340, 0.3720, 0.2410, 0.1490, 0.0]
      - [1.1710, 0.9340, 0.6970, 0.5060, 0.3550, 0.2310, 0.1430, 0.0]
      - [1.1500, 0.9210, 0.6920, 0.5060, 0.3570, 0.2330, 0.1450, 0.0]
      - [1.1810, 0.9510, 0.7210, 0.5320, 0.3780, 0.2480, 0.1540, 0.0]
      - [1.2580, 0.9000, 0.7020, 0.5220, 0.3770, 0.2750, 0.1700, 0.0]
      - [1.3690, 1.1000, 0.8510, 0.6410, 0.4550, 0.3050, 0.1960, 0.0]
      - [1.4850, 1.2300, 0.9750, 0.7440, 0.5450, 0.3640, 0.2250, 0.0]
      - [1.5941, 1.3400, 1.0860, 0.8450, 0.6280, 0.4240, 0.2630, 0.0]
# Side-force relation priors, body axes about the CG, per rad. The model's SIDE axis is -1.0 beta
# in wind axes; in body axes the drag adds about -CD (0.015 + 0.04 CL^2 + 0.0025/deg flap +
# 0.0035 gear = 0.16 at CL 1.2 and 30 deg flap): CYb about -1.16. No rudder side force.
side_force:
  CY0: {mean: 0.0, std: 0.02}
  CYb: {mean: -1.16, std: 0.25}
  CYdr: {mean: 0.0, std: 0.1}
# Normal-force slope prior per rad: the model's CL(alpha) table rises 3.25/rad between 0.04 and
# 0.174 rad (the approach alphas) times kCLge (1.1 above h/b 0.2), plus CD: CNa about 3.8; the
# wide std leaves the slope to the data (the vane fixes alpha's scale).
normal_force:
  CNa: {mean: 3.8, std: 1.0}
