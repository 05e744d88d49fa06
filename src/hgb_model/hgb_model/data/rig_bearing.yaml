# The rig's hybrid gas journal bearing (SI units, pressures absolute).
# The seed gives the orifices (4 x 2 mm, every 90 deg), the supply (7.5 bar gauge)
# and the 40 mm shaft; it gives neither the bearing's radius, length, clearance nor
# the orifices' feed length and axial position.  The values marked "chosen" are
# physically sound defaults for such a rig; `hgb-model calibrate` fits them to
# measured natural frequencies and damping factors.
radius: 0.020            # m; Oe40 mm shaft at the bearing (seed, section 2.1)
length: 0.040            # m; chosen: L/D = 1, usual for gas journal bearings
clearance: 25.0e-6       # m; chosen: radial clearance C/R = 1.25e-3, usual for air bearings of this size
viscosity: 1.82e-5       # Pa s; air at 20 degC
ambient_pressure: 101325.0   # Pa
supply_pressure: 851325.0    # Pa; 7.5 bar gauge + ambient (seed, section 2.2.1)
temperature: 293.15      # K; isothermal film (seed, Eq. 7)
gas_constant: 287.06     # J/(kg K); air
discharge_coefficient: 0.7   # -; orifice model only; chosen, typical of sharp-edged orifices
heat_capacity_ratio: 1.4     # -; air, orifice model only
# Orifice k at (k - 1) x 90 deg from +x (horizontal) towards +y (vertical, up):
# 2 and 4 are the vertical pair; chosen at mid-length.
# feed_length is the *effective* Hagen-Poiseuille length of the feed (Eq. 8):
# the piezo-driven pin throttles the orifice (seed, Fig. 5), and that throttle,
# not the few millimetres of 2 mm bore, restricts the flow.  A bare 5 mm bore
# would be ~1e4 times less resistive than the film (beta = 3 pi d^4/(32 C^3 l) ~ 6e4):
# the orifice would sit at the feed pressure and give no aerostatic stiffness
# (negative for the vertical pair).  300 m of 2 mm bore has the resistance of a
# 1 mm long annular gap of 14 um around the pin; it is chosen so that the centred
# film pressure at an orifice lies half way between ambient and feed (the classic
# design point of an aerostatic bearing), and it gives the paper's MRE Table 2
# quarter-bearing force at 4 bar (53 N against 55 N).  Calibration refits it.
orifices:
  - {angle_deg: 0.0, axial_position: 0.020, diameter: 0.002, feed_length: 300.0}
  - {angle_deg: 90.0, axial_position: 0.020, diameter: 0.002, feed_length: 300.0}
  - {angle_deg: 180.0, axial_position: 0.020, diameter: 0.002, feed_length: 300.0}
  - {angle_deg: 270.0, axial_position: 0.020, diameter: 0.002, feed_length: 300.0}
