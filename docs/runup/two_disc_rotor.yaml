# A two-disc rotor for two-plane balancing (docs/runup.md): the rig's rotor
# (src/hgb_model/hgb_model/data/rig_rotor.yaml: shaft, bearings, the disc at node 2,
# where the probes are) with a second steel disc, 100 mm across and 1.0 kg, at the
# shaft's far end (node 18, overhung 110 mm past the ball bearing): the second
# balancing plane.  Ip = m (D^2 + d^2) / 8 with d = 22 mm; Id = Ip / 2 + m t^2 / 12,
# t = 16.3 mm.
material: {E: 193.0e+9, G: 74.0e+9, rho: 7900.0}   # austenitic stainless steel
shaft:            # element k joins nodes k and k+1; lengths and diameters in m
  - {length: 0.020, outer_diameter: 0.022, inner_diameter: 0.0}   # 1: z 0-20 mm
  - {length: 0.020, outer_diameter: 0.022, inner_diameter: 0.0}   # 2: z 20-40 mm
  - {length: 0.030, outer_diameter: 0.022, inner_diameter: 0.0}   # 3: z 40-70 mm
  - {length: 0.030, outer_diameter: 0.022, inner_diameter: 0.0}   # 4: z 70-100 mm
  - {length: 0.030, outer_diameter: 0.030, inner_diameter: 0.0}   # 5: z 100-130 mm
  - {length: 0.020, outer_diameter: 0.040, inner_diameter: 0.0}   # 6: z 130-150 mm
  - {length: 0.020, outer_diameter: 0.040, inner_diameter: 0.0}   # 7: z 150-170 mm
  - {length: 0.030, outer_diameter: 0.030, inner_diameter: 0.0}   # 8: z 170-200 mm
  - {length: 0.030, outer_diameter: 0.022, inner_diameter: 0.0}   # 9: z 200-230 mm
  - {length: 0.030, outer_diameter: 0.022, inner_diameter: 0.0}   # 10: z 230-260 mm
  - {length: 0.030, outer_diameter: 0.022, inner_diameter: 0.0}   # 11: z 260-290 mm
  - {length: 0.030, outer_diameter: 0.022, inner_diameter: 0.0}   # 12: z 290-320 mm
  - {length: 0.030, outer_diameter: 0.022, inner_diameter: 0.0}   # 13: z 320-350 mm
  - {length: 0.020, outer_diameter: 0.030, inner_diameter: 0.0}   # 14: z 350-370 mm
  - {length: 0.020, outer_diameter: 0.030, inner_diameter: 0.0}   # 15: z 370-390 mm
  - {length: 0.055, outer_diameter: 0.022, inner_diameter: 0.0}   # 16: z 390-445 mm
  - {length: 0.055, outer_diameter: 0.022, inner_diameter: 0.0}   # 17: z 445-500 mm
discs:
  # 140 mm steel disc on the 22 mm shaft end, 1.5 kg: 12.6 mm thick;
  # Ip = m (D^2 + d^2) / 8, Id = Ip / 2 + m t^2 / 12
  - {node: 2, mass: 1.5, Ip: 3.765750e-03, Id: 1.902867e-03}
  - {node: 18, mass: 1.0, Ip: 1.310500e-03, Id: 6.794598e-04}
bearings:
  - {node: 7, type: gas}    # the hybrid gas bearing (hgb_model.film.bearing, data/rig_bearing.yaml)
  # ball bearing: the paper gives no stiffness; 3.34e6 N/m and 802 N s/m: calibrated with the gas bearing
  # (docs/fidelity.md: +-8% and +-27%), a small ball bearing in a compliant housing.
  - {node: 15, kxx: 3.34e+6, kxy: 0.0, kyx: 0.0, kyy: 3.34e+6, cxx: 802.0, cxy: 0.0, cyx: 0.0, cyy: 802.0}
