# A bed only 12 grains deep: ripple troughs reach bedrock early and the
# heights are limited by the sand supply.
name: shallow-bed
description: "Finite sand supply: a 12-grain bed whose troughs reach bedrock"
seed: 7
steps: 4000
lattice: { sites: 1024 }
model: { window: 32, shift: 8, beta_erosion: 1.0, beta_deposition: 1.0 }
initial: { kind: flat, height: 12, noise: 2 }
observe: { every: 50, quantities: [h_max, crest, trough, roughness, flowing] }
output: { profiles_every: 1000, spacetime: true }
