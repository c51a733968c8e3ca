# The paper's fig. 8: the ripple aspect ratio sigma(t) on a shallow bed.
# `ripples reproduce` runs it for S = 2, 4, 8, 16 (S/R = 1/16 .. 1/2).
name: sigma-evolution
description: "Fig. 8: aspect ratio sigma(t) and repose angle on a 20-grain bed (S swept by reproduce)"
seed: 8
steps: 3000
lattice: { sites: 2048 }
model: { window: 32, shift: 8, beta_erosion: 1.0, beta_deposition: 1.0 }
initial: { kind: flat, height: 20, noise: 2 }
observe: { every: 100, quantities: [h_max, ripples, sigma, repose] }
