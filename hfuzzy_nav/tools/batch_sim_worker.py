"""What simulate_batch's forkserver preloads: batch_sim, with its compiled
kernels loaded by one tiny run, so that every worker it forks starts with
them instead of loading them itself (about 0.35 s each, measured)."""
from hfuzzy_nav.tools.batch_sim import warm_kernels

warm_kernels()
