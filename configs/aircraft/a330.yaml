# Airbus A330 of the shared record shared/data/a330-climb (DAR frame "A/C Type=A330", variant not
# recorded; engines that record EPR: RR Trent 700 or PW4000). APPROXIMATE: there is no public
# flight-dynamics model of the A330, so mass properties and positions are estimates from public
# data, each with its source and error below. Geometry is Airbus's published A330-200/-300 wing
# (the two share it); length and inertia those of the -300. SI units, body axes (x forward,
# y right, z down) from the CG.
#
# What the estimates move: the moment coefficients Cl, Cm, Cn scale with the inertia (as it is
# wrong, they are wrong: about +-30 %); the forces, the wind and the coefficients Cx, Cy, CN do
# not depend on it. The thrust (hence Cx) carries the thrust model's error (about +-20 %).
name: Airbus A330-300 (approximate, public data)
type: A330-300         # the mapping's "A330" (the family) matches it; "A330-200" would not
approximate: true
reference:
  S: 361.6             # m^2, reference wing area (Airbus, A330 aircraft characteristics)
  b: 60.30             # m, span (A330-200/-300 before the neo)
  cbar: 7.26           # m, mean aerodynamic chord (approximate)
# The record's gross-weight channel GW: 319,800 .. 321,840 lb over the 292 s, mean 320,872 lb.
mass: 145545.0         # kg
# Inertia about the CG [kg m^2] from radii of gyration: I = m (R l)^2 with Rx = kx / b,
# Ry = ky / L, Rz = kz / ((b + L) / 2), the mean of JSBSim's B747 (0.154, 0.190, 0.243) and A320
# (0.136, 0.206, 0.247) at their default loads, with the A330-300's b = 60.3 m, L = 63.66 m and
# the recorded mass. (JSBSim's MD-11, 0.193, 0.276, 0.361, breaks Izz <= Ixx + Iyy and is left
# out.) The references spread by about +-15 % in R, +-30 % in I. Ixz: the B747's textbook
# Ixz / Izz = +0.0195 (its JSBSim ixz -970,000 slug ft^2, +J13), +-100 %.
inertia:
  Ixx: 1.113e7
  Iyy: 2.312e7
  Izz: 3.356e7
  Ixz: 6.5e5
# The FDR accelerometers' position is not documented for this frame: taken at the CG (the
# recorded CG is 28.6 .. 29.0 % MAC).
accelerometer_position: [0.0, 0.0, 0.0]
# Quarter chord of the MAC, 3.7 % MAC (0.27 m) ahead of the CG at 28.7 % MAC; its height is taken
# at the CG's (low wing with dihedral: within about 1 m). Used for h_b only.
aero_reference_point: [0.27, 0.0, 0.0]
# CG height above the ground on the main gear at zero pitch, and the main gear 1.6 m aft of the
# CG: estimates from the Airbus airport-planning drawings (fuselage 5.64 m across, floor about
# 4.6 m up at the doors), +-0.5 m. The radio height's point: the main-gear contact midpoint.
gear_height: 4.6
radio_altimeter: [-1.6, 0.0, 4.6]
# Flap lever detents CONF 0, 1, 1+F, 2, 3, FULL (0..5) -> flap angle [deg] (A330 FCOM; slats are
# not in this table), for a recorder that gives the lever position. The shared record's FLAP is
# the surface angle in degrees (14.25 deg = CONF 2 at the start of the climb) and needs no table.
flap_table: {0: 0.0, 1: 0.0, 2: 8.0, 3: 14.0, 4: 22.0, 5: 32.0}
engines:
  # Engine thrust lines at +-9.37 m from the fuselage centre line (Airbus drawings), about 1.5 m
  # below the CG (estimate, +-0.5 m); the x position does not enter the moments of a thrust along x.
  - name: left
    position: [5.0, -9.37, 1.5]
  - name: right
    position: [5.0, 9.37, 1.5]
# Thrust of one engine: JSBSim's generic high-bypass turbine tables (engine/trent_1000.xml, the
# same as configs/aircraft/787-8.yaml) scaled to 70,000 lbf (Trent 772B 71,100 lbf, PW4168A
# 68,600 lbf). Approximate (+-20 %): not a model of these engines.
thrust_model:
  type: jsbsim_turbine
  max_thrust: 311375.5     # N (70,000 lbf)
  bleed: 0.04
  idle_n1: 30.0            # %
  idle_n2: 60.0
  max_n1: 100.0
  max_n2: 100.0
  density_altitude: [-3048.0, 0.0, 3048.0, 6096.0, 9144.0, 12192.0, 15240.0, 18288.0]   # m
  idle_thrust:
    mach: [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    table:
      - [0.0430, 0.0488, 0.0528, 0.0694, 0.0899, 0.1183, 0.1467, 0.0]
      - [0.0500, 0.0501, 0.0335, 0.0544, 0.0797, 0.1049, 0.1342, 0.0]
      - [0.0040, 0.0047, 0.0020, 0.0272, 0.0595, 0.0891, 0.1203, 0.0]
      - [0.0,    0.0,    0.0,    0.0,    0.0276, 0.0718, 0.1073, 0.0]
      - [0.0,    0.0,    0.0,    0.0,    0.0474, 0.0868, 0.0900, 0.0]
      - [0.0,    0.0,    0.0,    0.0,    0.0,    0.0552, 0.0800, 0.0]
  mil_thrust:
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
# A generic transport's side-force prior (body axes, per rad): on the straight climb segments it is
# what separates sideslip from crosswind (without it sideslip drifts to 3-5 deg and the wind speed
# is 12 kt off; tests/test_compat_a330.py). No normal_force prior: on this climb the normal-force
# relation (thrust's normal component, flap retraction) drove the vane bias to 4 deg (compat.py).
side_force:
  CY0: {mean: 0.0, std: 0.02}
  CYb: {mean: -1.0, std: 0.3}
  CYdr: {mean: 0.2, std: 0.2}
