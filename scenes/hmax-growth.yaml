# The paper's fig. 10: growth and saturation of h_max on a finite bed.
# `ripples reproduce` runs it for S = 2, 4, 8, 16.
name: hmax-growth
description: "Fig. 10: h_max(t) grows and saturates on a 20-grain bed (S swept by reproduce)"
seed: 10
steps: 4000
lattice: { sites: 2048 }
model: { window: 32, shift: 8, beta_erosion: 1.0, beta_deposition: 1.0 }
initial: { kind: flat, height: 20, noise: 2 }
observe: { every: 100, quantities: [h_max, roughness, ripples] }
