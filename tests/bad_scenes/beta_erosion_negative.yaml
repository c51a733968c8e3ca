# `model.beta_erosion: -1` is negative (line 10); the error must name beta_erosion at 10:17.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model:
  window: 4
  shift: 1
  beta_erosion: -1
  beta_deposition: 1.0
initial:
  kind: flat
  height: 5
