# `initial.lo` is not a field of kind flat (line 15); the error must name initial.lo at 15:3.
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
initial:
  kind: flat
  height: 5
  lo: 1
