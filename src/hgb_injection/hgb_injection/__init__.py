"""Piezo-controlled air injection of the hybrid gas bearing: pressurisation strategies, per-orifice setpoints, actuator safety."""
