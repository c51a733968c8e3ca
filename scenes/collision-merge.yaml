# The paper's fig. 6: a small, fast ripple behind a large one on bedrock
# runs into it and the two merge.
name: collision-merge
description: "Fig. 6: a small fast ripple catches a large one on bedrock and they merge (S=3)"
seed: 6
steps: 2000
lattice: { sites: 512 }
model: { window: 32, shift: 3, beta_erosion: 1.0, beta_deposition: 1.0 }
initial:
  kind: bumps
  base: 0
  bumps:
    - { shape: triangle, position: 100, height: 20, width: 40 }
    - { shape: triangle, position: 220, height: 60, width: 120 }
observe: { every: 10, quantities: [h_max, crest, ripples, flowing] }
output: { profiles_every: 250, spacetime: true }
