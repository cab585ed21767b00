"""Everything physical: the hexapod, its AX-12A servos and power, gaits, terrain, sensors."""
