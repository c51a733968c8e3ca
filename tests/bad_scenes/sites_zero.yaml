# `lattice.sites: 0` is out of range (allowed 1..=2^31, line 6); the error must name sites at 6:10.
name: bad
seed: 1
steps: 10
lattice:
  sites: 0
model:
  window: 4
  shift: 1
  beta_erosion: 1.0
  beta_deposition: 1.0
initial:
  kind: flat
  height: 5
