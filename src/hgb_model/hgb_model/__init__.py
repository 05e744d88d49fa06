"""Modified Reynolds equation model of the hybrid gas bearing and finite-element rotor model; online predictions of the rotor's modes."""
