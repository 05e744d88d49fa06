# The rig's hybrid gas journal bearing (SI units, pressures absolute).
# The paper gives the orifices (4 x 2 mm, every 90 deg), the supply (7.5 bar gauge)
# and the 40 mm shaft; it gives neither the bearing's radius, length, clearance nor
# the orifices' restriction, feed volume and axial position.  The values marked
# "chosen" are physically sound defaults for such a rig; `hgb-model calibrate`
# fits the open ones to measured natural frequencies and damping factors.
radius: 0.020            # m; Oe40 mm shaft at the bearing (the paper, section 2.1)
length: 0.040            # m; chosen: L/D = 1, usual for gas journal bearings
clearance: 23.97e-6      # m; calibrated (Tables 3-4, docs/fidelity.md): C/R = 1.20e-3
viscosity: 1.82e-5       # Pa s; air at 20 degC
ambient_pressure: 101325.0   # Pa
supply_pressure: 851325.0    # Pa; 7.5 bar gauge + ambient (the paper, section 2.2.1)
temperature: 293.15      # K; isothermal film (the paper, Eq. 7)
gas_constant: 287.06     # J/(kg K); air
discharge_coefficient: 0.70  # -; the curtain's, from hgb-cfd table2 with k-epsilon (docs/cfd.md: 0.68-0.72 at 4-8 bar)
heat_capacity_ratio: 1.4     # -; air, orifice model only
pocket_polytropic_index: 1.33 # -; the closed volumes' (dead volumes, unthrottled bores): conduction to the wall of
                             # a 2 mm bore at 130 Hz, 3.5 bar (hgb_model.film.pockets.conduction_index); a throttled
                             # pocket's temperature is a state of its own (its energy balance)
# The feed (hgb_model.film.feeds, hgb_model.film.pockets): each orifice is the piezo pin's
# throttle (its annular gap, an isentropic nozzle of effective area throttle_area,
# m^2, calibrated to Tables 3-4 with C_d fixed at the CFD's), then the pocket of gas
# below the pin (pocket_volume, m^3; chosen: the 2 mm bore 1 mm deep, which Tables
# 3-4 cannot pin down, docs/fidelity.md), then the curtain pi d h where the jet
# enters the gap (the paper's CFD shows the pressure drop there) or the bore,
# whichever is smaller, with discharge coefficient C_d; both nozzles choke below
# the critical pressure ratio.  An orifice that is not fed holds its dead_volume (m^3;
# chosen: the same bore, closed at the pin or plug), open to the film.
injection_model: orifice
# Orifice k at (k - 1) x 90 deg from +x (horizontal) towards +y (vertical, up):
# 2 and 4 are the vertical pair; chosen at mid-length.
orifices:
  - {angle_deg: 0.0, axial_position: 0.020, diameter: 0.002, pocket_volume: 3.0e-9, throttle_area: 6.65e-8, dead_volume: 3.0e-9}
  - {angle_deg: 90.0, axial_position: 0.020, diameter: 0.002, pocket_volume: 3.0e-9, throttle_area: 6.65e-8, dead_volume: 3.0e-9}
  - {angle_deg: 180.0, axial_position: 0.020, diameter: 0.002, pocket_volume: 3.0e-9, throttle_area: 6.65e-8, dead_volume: 3.0e-9}
  - {angle_deg: 270.0, axial_position: 0.020, diameter: 0.002, pocket_volume: 3.0e-9, throttle_area: 6.65e-8, dead_volume: 3.0e-9}
