# Missing required key `model.shift` (no line of its own); the error must name model and shift.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model:
  window: 4
  beta_erosion: 1.0
  beta_deposition: 1.0
initial:
  kind: flat
  height: 5
