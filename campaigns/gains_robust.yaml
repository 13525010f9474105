# The robust law's position gains k, k1 on the grid of campaigns/gains.yaml, in calm water.
# python scripts/campaign.py campaigns/gains_robust.yaml --engine offline
name: gains_robust
scenario:
  base: paper
  duration: 300
  controller: {law: robust}
grid:
  controller.robust.k: [0.0075, 0.015, 0.03, 0.06, 0.12, 0.48]
  controller.robust.k1: [0.0025, 0.01, 0.04, 0.16, 0.64]
steady_after: 100
