# The paper's fig. 4: a flat, slightly noisy bed develops asymmetric ripples
# that coarsen. The default scene of `ripples` with no arguments.
name: ripple-evolution
description: "Fig. 4: ripples grow from a noisy flat bed and coarsen (R=32, S=8)"
seed: 42
steps: 3000
lattice: { sites: 1024 }
model: { window: 32, shift: 8, beta_erosion: 1.0, beta_deposition: 1.0 }
update: { order: synchronous, deposition: binomial }
effects: [deposition, erosion, transport]
transport: { hop: 1 }
initial: { kind: flat, height: 50, noise: 2 }
observe: { every: 50, quantities: [h_max, crest, trough, roughness, flowing, mass] }
output: { profiles_every: 500, spacetime: true }
