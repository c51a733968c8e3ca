# The paper's fig. 5: two ripples of similar size; the rear (upwind) one is
# a little smaller, hence faster, and catches up with the front one.
name: collision-exchange
description: "Fig. 5: two ripples of similar size meet and exchange"
seed: 5
steps: 4000
lattice: { sites: 512 }
model: { window: 32, shift: 8, beta_erosion: 1.0, beta_deposition: 1.0 }
initial:
  kind: bumps
  base: 10
  bumps:
    - { shape: triangle, position: 100, height: 36, width: 80 }
    - { shape: triangle, position: 250, height: 44, width: 90 }
observe: { every: 20, quantities: [h_max, crest, roughness, flowing] }
output: { profiles_every: 500, spacetime: true }
