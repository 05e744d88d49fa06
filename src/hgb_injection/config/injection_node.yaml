# injection_node defaults (SI units, pressures absolute).  The piezo calibration
# (feed pressure -> drive voltage) is a placeholder straight line until the rig's
# valves are calibrated; replace both tables with measured pairs.
injection_node:
  ros__parameters:
    driver: sim
    autostart: true
    strategy: none
    ambient_pressure: 101325.0
    supply_pressure: 851325.0         # 7.5 bar gauge (the paper, section 2.2.1)
    slew_rate: 2.0e+6
    control_rate: 50.0
    safe_voltage: 0.0
    piezo.table_pressure: [101325.0, 851325.0]
    piezo.table_voltage: [0.0, 120.0]
