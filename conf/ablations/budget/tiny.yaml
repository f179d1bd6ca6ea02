# profile=tiny: rows run at tiny's own sizes (CI: exercises every row's code path, measures nothing).
smad: {}
graph: {}
