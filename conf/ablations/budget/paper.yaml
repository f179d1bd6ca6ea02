# profile=paper: rows run at the paper's sizes (40k nodes for A4 / C4, the paper profile's training length).
smad: {}
graph: {}
