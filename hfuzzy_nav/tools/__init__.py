"""What a roboticist runs around the graph: the launcher, the in-process
simulator, bags (recorder, player, repair), analysis, plots, control
surfaces and benchmarks."""
