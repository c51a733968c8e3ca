# `effects` lists erosion twice (line 15); the error must name effects at 15:1.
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
effects: [deposition, erosion, erosion]
