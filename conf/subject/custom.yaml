# A subject built by `smaga extract` from the user's own video / images / dataset: give it a name.
name: ???
kind: extracted
