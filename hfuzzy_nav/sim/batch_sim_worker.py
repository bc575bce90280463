"""What simulate_batch's forkserver preloads: batch_sim, with its compiled
formulas loaded by tiny runs, so that every worker it forks starts with them
instead of loading them itself. A warm-up that fails only costs that time:
the workers load them then."""
from hfuzzy_nav.sim.batch_sim import warm_kernels

try:
    warm_kernels()
except Exception:   # noqa: BLE001 - an optimisation; the server must come up regardless
    pass
