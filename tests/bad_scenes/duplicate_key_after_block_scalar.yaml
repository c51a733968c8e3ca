# A duplicate model: on line 11, after a block scalar whose text holds 'seed: 5'.
name: a
description: |
  text
  more
  seed: 5
seed: 1
steps: 10
lattice: {sites: 64}
model: {window: 8, shift: 2, beta_erosion: 1, beta_deposition: 1}
model: {window: 8, shift: 2, beta_erosion: 1, beta_deposition: 1}
initial: {kind: flat, height: 3}
