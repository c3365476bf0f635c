# The project's own JSBSim aircraft 737-phenomena: the JSBSim 1.3.3 Boeing 737 with added
# aerodynamic terms of known size that carry the paper's section-VI findings (directional
# stability falling in sideslip and near the ground, rudder effectiveness lost near the ground at
# large sideslip, yaw damping turning unstable there, a crosswind-induced nose-down Cm in ground
# effect, beta-dot and alpha-dot terms whose hysteresis loops have a known direction). The terms
# and their sizes are listed in the fileheader note of its JSBSim file.
#
# Where its files are: issue 11 asked for the aircraft "in configs/aircraft/ with its JSBSim
# files". This processing config is here; the JSBSim XML is in the packaged project root,
# neurofuzzy/simulation/jsbsim_root/aircraft/737-phenomena/737-phenomena.xml, because the
# simulator and the virtual wind tunnel load every model from that one root
# (neurofuzzy.simulation.jsbsim_root.open_fdm: JSBSim resolves aircraft/<model>/ and the shared
# engine/ files under it), and the root travels with the installed package.
#
# Mass, inertia, geometry, engines and the priors are those of configs/aircraft/737.yaml: the
# added terms change only the aerodynamics. Its true derivatives come from the wind tunnel
# (neurofuzzy.simulation.wind_tunnel.true_derivatives) as for the 737.
name: JSBSim Boeing 737 with the paper's phenomena (737-phenomena)
# SI units, body axes (x forward, y right, z down). Source values in the comments (JSBSim's
# English units); see ../shared/notes/jsbsim-737.md for how they were measured.
type: "737"            # checked against a mapping's aircraft_type (docs/aircraft-config.md)
jsbsim_model: "737-phenomena"
reference:
  S: 108.789460      # m^2   (1171 ft^2)
  b: 28.864560       # m     (94.7 ft)
  cbar: 3.752088     # m     (12.31 ft)
mass: 48534.4        # kg    (107,000 lb with the default fuel)
# Inertia tensor about the CG [kg m^2]. JSBSim's inertia/ixz-slugs_ft2 = 19,109 enters its tensor as
# +J13, i.e. the textbook product of inertia Ixz (J13 = -Ixz) is -19,109 slug ft^2.
inertia:
  Ixx: 802064.4      # 591,572.3 slug ft^2 (inertia/ixx-slugs_ft2 at the default fuel load)
  Iyy: 2087353.2     # 1,539,552.7
  Izz: 2692973.6     # 1,986,235.4
  Ixz: -25908.5      # textbook Ixz (JSBSim J13 = +19,109.1 slug ft^2); verified by tests/test_coefficients.py
# CG in JSBSim's structural frame (x aft, y right, z up) [m]: x=610.813, y=0, z=-35.065 in
# (inertia/cg-x-in, cg-z-in at the default fuel load; fuel burn moves it by < 0.02 in per minute).
cg_structural: [15.51465, 0.0, -0.89066]
# Where the accelerometers sit, body axes relative to the CG [m]. JSBSim's accelerations/N* are at the CG.
accelerometer_position: [0.0, 0.0, 0.0]
# Aerodynamic reference point (JSBSim AERORP, structural x=625, z=24 in) relative to the CG, body
# axes [m]. JSBSim's aero/h_b-mac-ft is the height of THIS point above the ground over the span.
aero_reference_point: [-0.36035, 0.0, -1.50026]
# Height of the CG above the ground with the main gear on the ground, wings level, zero pitch [m]
# (main-gear contact points at z = -84 in, CG at z = -35.065 in; gear compression not included).
gear_height: 1.2430
# The point whose height above the ground the radio-height channel gives, body axes from the CG
# [m]: the midpoint of the main-gear contact points (structural x=648, y=+-100, z=-84 in), as an
# altimeter calibrated to read 0 at main-gear touchdown (and the simulator's h_radio) does. The
# filter's measurement model h_radio = h_cg - (L_EB r)_down uses it, so the state's h is the CG
# height (1.32 m above the radio height at 5 deg pitch).
radio_altimeter: [-0.94455, 0.0, 1.24294]
# Flap angle [deg] of JSBSim's fcs/flap-pos-norm: the 8 equal steps of the 737.xml flap traverse
# (fcs/flap-pos-deg stays 0 in this model); the table of a normalised flap channel.
flap_table: {0.0: 0.0, 0.125: 1.0, 0.25: 2.0, 0.375: 5.0, 0.5: 10.0, 0.625: 15.0, 0.75: 25.0, 0.875: 30.0, 1.0: 40.0}
engines:
  # Thrust acts along body x; positions relative to the CG, body axes [m]
  # (structural x=540, y=-+193, z=-40 in; engine[0] is the left one).
  - name: left
    position: [1.79865, -4.9022, 0.12534]
  - name: right
    position: [1.79865, 4.9022, 0.12534]
# Thrust of one engine from its spool speed: JSBSim FGTurbine with the CFM56 engine file
# (jsbsim/engine/CFM56.xml): T = (1 - bleed) max_thrust [Idle + (1 - Idle) Mil N2n^2],
# N2n = (N2 - idle_n2) / (max_n2 - idle_n2); Idle, Mil tables of Mach (rows) and density
# altitude (columns, JSBSim's -10000 ... 60000 ft in m). Outside the table ranges JSBSim holds the
# edge values.
thrust_model:
  type: jsbsim_turbine
  max_thrust: 88964.4323   # N (<milthrust> 20000 lbf)
  bleed: 0.04
  idle_n1: 30.0            # %
  idle_n2: 60.0
  max_n1: 100.0
  max_n2: 100.0
  density_altitude: [-3048.0, 0.0, 3048.0, 6096.0, 9144.0, 12192.0, 15240.0, 18288.0]   # m
  idle_thrust:             # IdleThrust, fraction of max_thrust
    mach: [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    table:
      - [0.0420, 0.0436, 0.0528, 0.0694, 0.0899, 0.1183, 0.1467, 0.0]
      - [0.0500, 0.0501, 0.0335, 0.0544, 0.0797, 0.1049, 0.1342, 0.0]
      - [0.0040, 0.0047, 0.0020, 0.0272, 0.0595, 0.0891, 0.1203, 0.0]
      - [0.0,    0.0,    0.0,    0.0,    0.0276, 0.0718, 0.1073, 0.0]
      - [0.0,    0.0,    0.0,    0.0,    0.0174, 0.0468, 0.0900, 0.0]
      - [0.0,    0.0,    0.0,    0.0,    0.0,    0.0422, 0.0700, 0.0]
  mil_thrust:              # MilThrust, fraction of the thrust above idle
    mach: [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2]
    table:
      - [1.2600, 1.0000, 0.7400, 0.5340, 0.3720, 0.2410, 0.1490, 0.0]
      - [1.1710, 0.9340, 0.6970, 0.5060, 0.3550, 0.2310, 0.1430, 0.0]
      - [1.1500, 0.9210, 0.6920, 0.5060, 0.3570, 0.2330, 0.1450, 0.0]
      - [1.1810, 0.9510, 0.7210, 0.5320, 0.3780, 0.2480, 0.1540, 0.0]
      - [1.2580, 1.0200, 0.7820, 0.5820, 0.4170, 0.2750, 0.1700, 0.0]
      - [1.3690, 1.1200, 0.8710, 0.6510, 0.4750, 0.3150, 0.1950, 0.0]
      - [0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0]
# Aerodynamic side-force relation a_y = qbar S / m (CY0 + CYb beta + CYdr dr), priors for the
# compatibility check (body axes about the CG, per rad; JSBSim 737: CYb -1.0 in wind axes,
# -1.19 body axes about the CG, no rudder side force).
side_force:
  CY0: {mean: 0.0, std: 0.02}
  CYb: {mean: -1.19, std: 0.25}
  CYdr: {mean: 0.0, std: 0.1}
# Normal-force relation a_N = qbar S / m (CN0 + CNa alpha) for the compatibility check: reads
# alpha (hence the vertical wind) between the 1-Hz vane samples from the 8-Hz a_N. Prior of the
# normal-force slope, body axes, per rad (JSBSim 737 in landing configuration: CL_alpha 4.35,
# CN_alpha about 4.5; the wide std leaves the slope to the data: the vane fixes alpha's scale, so
# the downstream C_N and its derivatives do not inherit this prior). CN0 is a random walk.
normal_force:
  CNa: {mean: 4.5, std: 1.0}
