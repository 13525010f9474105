"""Boat-side manoeuvring trials: the trial node around ship_core.trials."""
