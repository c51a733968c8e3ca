# hi below lo on line 10; a block scalar after it holds a decoy initial.hi.
name: a
seed: 1
steps: 10
lattice: {sites: 64}
model: {window: 8, shift: 2, beta_erosion: 1, beta_deposition: 1}
initial:
  kind: uniform
  lo: 5
  hi: 3
description: |
  initial:
    hi: 3 was a typo
