# Missing required key `initial` (no line of its own); the error must name initial.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model:
  window: 4
  shift: 1
  beta_erosion: 1.0
  beta_deposition: 1.0
