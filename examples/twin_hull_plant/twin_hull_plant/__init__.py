"""A twin-propeller hull simulator that keeps the lockstep plant contract of the ship SIL."""
