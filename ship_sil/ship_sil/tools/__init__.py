"""Tools: controller re-simulation from a bag, the smoke test, the DDS ping-pong floor."""
