# The paper's own model (docs/fidelity.md, "The paper's own model"): its Eq. 8 feed law
# (Hagen-Poiseuille flow in the feed pipe at the film density), no pocket, no throttle,
# no dead volume; the rest as the rig's bearing file.  The feed pipe's length is the
# start of hgb-model calibrate --reference paper-mre, which fits it (with the clearance
# and the ball bearing) to the paper's own MRE columns of Tables 3-4.
radius: 0.02
length: 0.04
clearance: 3.0e-05   # m; the start of the fit (docs/fidelity.md)
viscosity: 1.82e-05
ambient_pressure: 101325.0
supply_pressure: 851325.0
temperature: 293.15
gas_constant: 287.06
discharge_coefficient: 0.7
heat_capacity_ratio: 1.4
pocket_polytropic_index: 1.0
injection_model: paper
orifices:
- {angle_deg: 0.0, axial_position: 0.02, diameter: 0.002, pocket_volume: 0.0, throttle_area: 0.0,
  dead_volume: 0.0, feed_length: 300.0}
- {angle_deg: 90.0, axial_position: 0.02, diameter: 0.002, pocket_volume: 0.0, throttle_area: 0.0,
  dead_volume: 0.0, feed_length: 300.0}
- {angle_deg: 180.0, axial_position: 0.02, diameter: 0.002, pocket_volume: 0.0, throttle_area: 0.0,
  dead_volume: 0.0, feed_length: 300.0}
- {angle_deg: 270.0, axial_position: 0.02, diameter: 0.002, pocket_volume: 0.0, throttle_area: 0.0,
  dead_volume: 0.0, feed_length: 300.0}
