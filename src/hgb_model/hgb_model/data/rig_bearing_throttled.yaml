# A candidate default, not the shipped one (docs/fidelity.md, "A throttle in series"):
# the curtain at the CFD's discharge coefficient (hgb-cfd table2: 0.86-0.91 at 6-8 bar)
# behind a throttle in series, the piezo pin's annular gap, fitted with the clearance,
# pocket and ball bearing to Tables 3-4 (1.0 % and 0.007).  Use it with
#   --bearing <this file> --rotor <rig_rotor_throttled.yaml>
# The rig's hybrid gas journal bearing (SI units, pressures absolute).
# The seed gives the orifices (4 x 2 mm, every 90 deg), the supply (7.5 bar gauge)
# and the 40 mm shaft; it gives neither the bearing's radius, length, clearance nor
# the orifices' feed length and axial position.  The values marked "chosen" are
# physically sound defaults for such a rig; `hgb-model calibrate` fits them to
# measured natural frequencies and damping factors.
radius: 0.020            # m; Oe40 mm shaft at the bearing (seed, section 2.1)
length: 0.040            # m; chosen: L/D = 1, usual for gas journal bearings
clearance: 23.89e-6      # m; calibrated (Tables 3-4, docs/fidelity.md): C/R = 1.19e-3
viscosity: 1.82e-5       # Pa s; air at 20 degC
ambient_pressure: 101325.0   # Pa
supply_pressure: 851325.0    # Pa; 7.5 bar gauge + ambient (seed, section 2.2.1)
temperature: 293.15      # K; isothermal film (seed, Eq. 7)
gas_constant: 287.06     # J/(kg K); air
discharge_coefficient: 0.9   # -; the curtain's, from hgb-cfd table2 (docs/cfd.md: 0.86-0.91 at 6-8 bar)
heat_capacity_ratio: 1.4     # -; air, orifice model only
# The feed (hgb_model.feeds): each orifice is an orifice restrictor with discharge
# coefficient C_d, through the curtain pi d h where the jet enters the gap (the
# seed's CFD shows the pressure drop there) or the bore, whichever is smaller,
# choked below the critical pressure ratio, behind a throttle in series (the piezo
# pin's annular gap): throttle_area, m^2, effective, calibrated to Tables 3-4 with
# C_d fixed at the CFD's (docs/fidelity.md).  Below the piezo pin a pocket of gas
# (the 2 mm bore between pin and film, open to the film) stores gas at the
# film's pressure at the orifice: pocket_volume, m^3.
injection_model: orifice
# Orifice k at (k - 1) x 90 deg from +x (horizontal) towards +y (vertical, up):
# 2 and 4 are the vertical pair; chosen at mid-length.
orifices:
  - {angle_deg: 0.0, axial_position: 0.020, diameter: 0.002, pocket_volume: 3.7e-10, throttle_area: 6.32e-8}
  - {angle_deg: 90.0, axial_position: 0.020, diameter: 0.002, pocket_volume: 3.7e-10, throttle_area: 6.32e-8}
  - {angle_deg: 180.0, axial_position: 0.020, diameter: 0.002, pocket_volume: 3.7e-10, throttle_area: 6.32e-8}
  - {angle_deg: 270.0, axial_position: 0.020, diameter: 0.002, pocket_volume: 3.7e-10, throttle_area: 6.32e-8}
