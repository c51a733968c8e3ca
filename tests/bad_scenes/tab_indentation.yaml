# Tab used for indentation (line 9, before shift); YAML forbids tabs there; the error must give line 9.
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
