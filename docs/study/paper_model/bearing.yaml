# Calibrated by hgb-model calibrate: clearance = 3.49723e-05 +- 1.9e-06 m, feed_length = 448.781 +- 35 m, ball_stiffness = 2.73335e+06 +- 6.8e+05 N/m, ball_damping = 1771.5 +- 1.1e+03 N s/m
# rms residual 0.0736 -> 0.0134; from docs/study/paper_model_bearing.yaml (see its comments for where the other numbers come from)
# fitted to hgb_model/data/paper_tables34.csv (sha256 9378c586420a285fec131274b5d84f274d97e2560b678f92c74827007522fe80), 9 points, mre_frequency_hz
# hgb-fit: 3b38acf656b8c91f
radius: 0.02
length: 0.04
clearance: 3.497226757377609e-05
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
  dead_volume: 0.0, feed_length: 448.78089551543536}
- {angle_deg: 90.0, axial_position: 0.02, diameter: 0.002, pocket_volume: 0.0, throttle_area: 0.0,
  dead_volume: 0.0, feed_length: 448.78089551543536}
- {angle_deg: 180.0, axial_position: 0.02, diameter: 0.002, pocket_volume: 0.0, throttle_area: 0.0,
  dead_volume: 0.0, feed_length: 448.78089551543536}
- {angle_deg: 270.0, axial_position: 0.02, diameter: 0.002, pocket_volume: 0.0, throttle_area: 0.0,
  dead_volume: 0.0, feed_length: 448.78089551543536}
