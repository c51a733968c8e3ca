# BFS with an explicit angle of repose: the avalanche effect switched on
# (off by default), to show what a postulated repose angle adds to BFS.
name: bfs-avalanche
description: "BFS on a 20-grain bed with avalanches beyond 2 grains per site"
seed: 23
steps: 4000
lattice: { sites: 2048 }
model: { window: 32, shift: 8, beta_erosion: 1.0, beta_deposition: 1.0 }
effects: [deposition, erosion, transport, avalanche]
avalanche: { slope: 2 }
initial: { kind: flat, height: 20, noise: 2 }
observe: { every: 100, quantities: [h_max, ripples, sigma, repose] }
