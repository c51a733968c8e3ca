# The paper's fig. 5: two ripples of similar size on bedrock (no sand
# between them, so no new ripples form there). The rear, smaller one is
# faster, catches up, and the two exchange roles: the front ripple loses
# mass to the rear one, speeds up and detaches. Needs a small shift: at
# S = 8 ripples of this size all move at the same speed and never meet
# (docs/findings.md).
name: collision-exchange
description: "Fig. 5: two ripples of similar size meet on bedrock and exchange (S=3)"
seed: 5
steps: 2000
lattice: { sites: 512 }
model: { window: 32, shift: 3, beta_erosion: 1.0, beta_deposition: 1.0 }
initial:
  kind: bumps
  base: 0
  bumps:
    - { shape: triangle, position: 100, height: 20, width: 40 }
    - { shape: triangle, position: 185, height: 25, width: 50 }
observe: { every: 10, quantities: [h_max, crest, ripples, flowing] }
output: { profiles_every: 250, spacetime: true }
