# Wrong type: `steps` is a string, not an integer (line 4); the error must name steps at 4:8.
name: bad
seed: 1
steps: many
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
