# Everything a stage writes lives under root: data/, models/, reports/.
root: .
