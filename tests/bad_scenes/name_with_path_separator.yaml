# `name` is also the default output folder, so `../escape` is refused (value at 2:7); the error must name name and the allowed characters.
name: ../escape
seed: 1
steps: 10
lattice: { sites: 64 }
model: { window: 4, shift: 1, beta_erosion: 1.0, beta_deposition: 1.0 }
initial: { kind: flat, height: 5 }
