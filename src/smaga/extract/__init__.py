"""`smaga extract`: videos, image folders and public dataset layouts -> the prepared-subject layout."""
