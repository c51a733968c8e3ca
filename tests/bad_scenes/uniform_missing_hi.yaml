# Kind uniform needs `hi`, which is missing; the error must name hi and point at initial (line 12:1).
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
  kind: uniform
  lo: 1
