# Run-ups through the stability threshold: no injection (strategy a, the model's threshold
# near 11900 rpm) and the paper's strategy b, each from well below it at 100 rpm/s.  On the
# twin the journal touches down past the threshold (sensor_node: ERROR); on the rig, stop the
# run-up by hand at the first sign of growth.  hgb-campaign run campaigns/threshold_runup.yaml --out OUT
steps:
  - {label: a run-up, ramp: {from: 10000, to: 13500, rpm_per_s: 100}, strategy: a, settle_s: 3}
  - {label: b run-up, ramp: {from: 15000, to: 19000, rpm_per_s: 100}, strategy: b, settle_s: 3}
