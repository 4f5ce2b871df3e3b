"""Monte Carlo on any mission: uncertainty specifications, the batched block solver, outputs,
statistics and their gradients."""
