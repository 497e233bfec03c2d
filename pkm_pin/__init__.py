"""pkm_pin: elastodynamics of robots (serial arms and parallel kinematic machines) on Pinocchio."""
