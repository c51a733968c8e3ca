# S = 0: the window is centred on the site, the flow has no asymmetry and a
# flat bed stays flat (compare ripple-evolution, identical but for S).
name: symmetric-window
description: "Control: S=0 (centred window), the flat bed does not form ripples"
seed: 42
steps: 3000
lattice: { sites: 1024 }
model: { window: 32, shift: 0, beta_erosion: 1.0, beta_deposition: 1.0 }
initial: { kind: flat, height: 50, noise: 2 }
observe: { every: 50, quantities: [h_max, roughness, flowing] }
output: { spacetime: true }
