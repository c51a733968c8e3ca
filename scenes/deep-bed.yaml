# A bed 1000 grains deep: bedrock is never reached and the ripples keep
# growing over the run.
name: deep-bed
description: "Deep bed (1000 grains): bedrock is never reached, heights keep growing"
seed: 11
steps: 4000
lattice: { sites: 1024 }
model: { window: 32, shift: 8, beta_erosion: 1.0, beta_deposition: 1.0 }
initial: { kind: flat, height: 1000, noise: 2 }
observe: { every: 50, quantities: [h_max, crest, trough, roughness, flowing] }
output: { profiles_every: 1000, spacetime: true }
