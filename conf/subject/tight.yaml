# Control: tight clothing that follows the body, little secondary motion.
name: tight
kind: synthetic
phenotype: {gender: 0.5, age: 0.5, muscle: 0.6, weight: 0.4, height: 0.5, proportions: 0.5}
garment:
  kind: tight
  length: 0.25
  flare: 1.0
  stretch_compliance: 1.0e-8
  bend_compliance: 1.0e-5
  shear_compliance: 1.0e-6
  damping: 0.5
  mass_per_area: 0.2
  tether_compliance: 1.0e-1
  clearance: 0.012
  thickness: 0.008
  preroll: 2.0
motion:
  # six clips for training (with synth.augment_speeds' retimed copies); test_pose and ood in no form among them
  train: [walk, run, jump, kick, punch, dance_a]
  test_pose: [dance_b, spin]
  ood: [spinkick]
  ood_speed: 1.0
