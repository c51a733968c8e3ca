# `model.window: 0` is out of range (allowed 1..=2^24, line 8); the error must name window at 8:11.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model:
  window: 0
  shift: 1
  beta_erosion: 1.0
  beta_deposition: 1.0
initial:
  kind: flat
  height: 5
