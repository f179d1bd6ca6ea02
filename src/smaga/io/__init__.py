"""File formats shared by the stages: atomic writes, images, the prepared-subject layout."""
