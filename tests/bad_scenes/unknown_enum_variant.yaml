# Unknown variant `update.order: sideways` (line 16); the error must name order/sideways and list the allowed orders, at 16:10.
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
update:
  order: sideways
