# Short, mildly flared, stiffer skirt: less swing than skirt_long.
name: skirt_short
kind: synthetic
phenotype: {gender: 0.0, age: 0.3, muscle: 0.4, weight: 0.4, height: 0.4, proportions: 0.5}
garment:
  kind: skirt
  length: 0.3
  flare: 1.5
  stretch_compliance: 1.0e-7
  bend_compliance: 1.0e-4
  shear_compliance: 1.0e-4
  damping: 0.03
  mass_per_area: 0.25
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
