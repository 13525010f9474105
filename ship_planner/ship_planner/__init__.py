"""Reference planner: feasible reference trajectories of the underactuated ship."""
