"""Analysis of recorded runs: metrics, the paper's figures, campaign figures (no ROS)."""
