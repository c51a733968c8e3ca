# Unknown top-level key `colour` (line 5); the error must name colour at 5:1.
name: bad
seed: 1
steps: 10
colour: red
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
