# The paper's fig. 6: a small, fast ripple behind a large one runs into it
# and the two merge.
name: collision-merge
description: "Fig. 6: a small fast ripple catches a large one and they merge"
seed: 6
steps: 4000
lattice: { sites: 512 }
model: { window: 32, shift: 8, beta_erosion: 1.0, beta_deposition: 1.0 }
initial:
  kind: bumps
  base: 10
  bumps:
    - { shape: triangle, position: 100, height: 14, width: 40 }
    - { shape: triangle, position: 250, height: 60, width: 120 }
observe: { every: 20, quantities: [h_max, crest, roughness, flowing] }
output: { profiles_every: 500, spacetime: true }
