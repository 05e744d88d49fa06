"""Modal identification (natural frequencies, damping factors, whirl) of the rotor from the probe signals, online and offline."""
