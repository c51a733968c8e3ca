# Duplicate top-level key `seed` (second one on line 5); the error must name seed at 5:1.
name: bad
seed: 1
steps: 10
seed: 2
lattice:
  sites: 64
model:
  window: 4
  shift: 1
  beta_erosion: 1.0
  beta_deposition: 1.0
initial:
  kind: flat
  height: 5
