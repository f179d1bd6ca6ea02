# A soft, long, strongly flared dress hem on a male phenotype: the most swing.
name: dress
kind: synthetic
phenotype: {gender: 1.0, age: 0.5, muscle: 0.5, weight: 0.6, height: 0.6, proportions: 0.5}
garment:
  kind: dress
  length: 0.7
  flare: 2.2
  stretch_compliance: 1.0e-7
  bend_compliance: 1.0e-2
  shear_compliance: 3.0e-4
  damping: 0.01
  mass_per_area: 0.15
  tether_compliance: 0.0
  clearance: 0.012
  thickness: 0.008
  preroll: 2.0
motion:
  # six clips for training (with synth.augment_speeds' retimed copies); test_pose and ood in no form among them
  train: [walk, run, jump, kick, punch, dance_a]
  test_pose: [dance_b, spin]
  ood: [spinkick]
  ood_speed: 1.0
