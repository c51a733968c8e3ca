# `name` is the default output folder, and `X.partial` is where the run of scene `X` works until it finishes: refused (value at 2:7).
name: ripples.partial
seed: 1
steps: 10
lattice: { sites: 64 }
model: { window: 4, shift: 1, beta_erosion: 1.0, beta_deposition: 1.0 }
initial: { kind: flat, height: 5 }
