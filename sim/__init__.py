"""The PyBullet world, simulated devices behind the drivers' interfaces, and protocol emulators."""
