# The printed law's position gains k, k1 around the paper's (0.03, 0.01), in calm water.
# python scripts/campaign.py campaigns/gains.yaml   (results in campaigns/gains/)
name: gains
scenario:
  base: paper
  duration: 300
  gains: {derivative: printed}
grid:
  gains.k: [0.0075, 0.015, 0.03, 0.06, 0.12, 0.48]
  gains.k1: [0.0025, 0.01, 0.04, 0.16, 0.64]
steady_after: 100
