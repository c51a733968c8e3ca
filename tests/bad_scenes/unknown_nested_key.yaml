# Unknown key `model.windw` (typo of window, line 8); the error must name windw at 8:3.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model:
  windw: 4
  shift: 1
  beta_erosion: 1.0
  beta_deposition: 1.0
initial:
  kind: flat
  height: 5
