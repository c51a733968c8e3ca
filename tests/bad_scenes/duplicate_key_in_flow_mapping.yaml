# Duplicate key `model.window` inside a flow mapping (second one at 6:21); the error must name model.window there.
name: bad
seed: 1
steps: 10
lattice: { sites: 64 }
model: { window: 4, window: 8, shift: 1, beta_erosion: 1.0, beta_deposition: 1.0 }
initial: { kind: flat, height: 5 }
