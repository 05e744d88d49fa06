"""Piezo-controlled air injection of the hybrid gas bearing: the injection node, setpoint limits, slew rate, safe state, the NI-DAQmx output driver, the closed-loop supervisor."""
