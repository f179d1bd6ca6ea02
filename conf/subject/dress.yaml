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
  damping: 0.01
  mass_per_area: 0.15
motion:
  train: [spin, dance_b]
  test_pose: [dance_a]
  ood: [spinkick]
  ood_speed: 1.0
