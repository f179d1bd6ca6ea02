# Long flared skirt on a spinning / dancing body: the headline loose-garment case.
name: skirt_long
kind: synthetic
phenotype: {gender: 0.0, age: 0.5, muscle: 0.5, weight: 0.5, height: 0.5, proportions: 0.5}
garment:
  kind: skirt
  length: 0.55
  flare: 1.9
  stretch_compliance: 1.0e-7
  bend_compliance: 1.0e-3
  damping: 0.02
  mass_per_area: 0.2
motion:
  train: [spin, dance_a]
  test_pose: [dance_b]
  ood: [spinkick]
  ood_speed: 1.0
