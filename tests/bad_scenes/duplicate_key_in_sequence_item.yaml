# Duplicate key `position` inside a bump (line 11); the error must name position and give line 11.
name: bad
seed: 1
steps: 10
lattice: { sites: 64 }
model: { window: 4, shift: 1, beta_erosion: 1.0, beta_deposition: 1.0 }
initial:
  kind: bumps
  base: 5
  bumps:
    - { position: 10, position: 20, height: 3, width: 4 }
