# `model.beta_deposition: .inf` is not finite (line 11); the error must name beta_deposition at 11:20.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model:
  window: 4
  shift: 1
  beta_erosion: 1.0
  beta_deposition: .inf
initial:
  kind: flat
  height: 5
