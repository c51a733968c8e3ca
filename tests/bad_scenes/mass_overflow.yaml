# Heights near u64::MAX (line 14): the total mass overflows the kernel's integers; the error must name initial and the mass limit, at 12:1.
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
  height: 18446744073709551000
