"""File formats shared by the stages: atomic writes, images, the prepared-subject layout, and the locked,
journaled outputs of the training stages (`outputs`)."""
