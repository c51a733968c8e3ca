# "seed" quoted on line 3 and plain on line 8.
name: a
"seed": 1
steps: 10
lattice: {sites: 64}
model: {window: 8, shift: 2, beta_erosion: 1, beta_deposition: 1}
initial: {kind: flat, height: 3}
seed: 2
