# A sine whose 2·periods is a multiple of the sites is 0 at every site:
# the amplitude would be silently ignored (a flat bed).
name: sine-flat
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
  kind: sine
  mean: 10
  amplitude: 3
  periods: 32
