"""Lyapunov-weighted dynamics: walker populations that find elliptic islands
(alpha < 0) and the most chaotic regions (alpha > 0), with the large-deviation
estimator Lambda(alpha). See docs/lwd.md.

The Lyapunov-weighted dynamics (LWD) driver, in the style of emcee's
``EnsembleSampler``: ``LWD(system, alpha, ...)``, ``sample(n_blocks)`` (a
generator yielding a ``State`` per block), ``run(n_blocks)`` (to the end,
with a progress bar, returning a ``Result``). ``driver`` is the loop; the
pieces it calls live next to it: ``resample`` (cloning decisions),
``keys`` (keyed randomness and walker ids), ``history`` (the recorded
walkers), ``steppers`` (the block step: where it runs), ``ancestry``,
``setup`` (parameters, initial points, the population), ``backends``
(storage), ``meta`` (parameters and resume checks).

Algorithm (Tailleur & Kurchan 2007; cloning of Giardina, Kurchan & Peliti
2006): N walkers, each a phase point plus a tangent vector, follow the noisy
dynamics of the engine (after every collision k += eps g1, p += eps g2).
Every block of ``tau`` collisions the engine returns each walker's
log-stretch A_i of its tangent vector; walker i gets weight exp(alpha A_i)
and the population is resampled back to N walkers (systematic resampling by
default, multinomial as an option; ``resample`` gives the arithmetic).
Where it runs (``steppers``, chosen once per ``sample`` call): small
populations run whole blocks on the device, many per launch
(``pybill.lwd.device``: advance, weights, resampling, copies); larger ones
block by block (the resampling of one large table on the device, else
weights on the device and indices in numpy; copies inside the next
advance). The numbers are the same, bit for bit. Clones keep their parent's phase point and tangent
vector and then draw their own noise (fresh ids). The estimator

    Lambda(alpha) = (1 / (M tau)) sum_{blocks after warm-up} log(mean_i exp(alpha A_i))

is the large-deviation (topological-pressure-like) function per collision:
Lambda(0) = 0, Lambda'(0) = the ordinary Lyapunov exponent of the noisy
dynamics, and its curvature measures the fluctuations of finite-time
exponents. alpha < 0 drives the walkers to the most stable regions
(elliptic islands, then parabolic orbits), alpha > 0 to the most unstable.

Batched runs: ``system`` may be a list of G tables; the population then holds
G groups of ``n_walkers`` walkers (one Population on the device, walkers of
table g at indices g*n .. (g+1)*n - 1), each group resampled within itself,
all groups in one vectorised numpy call. Lambda, ESS and ancestry are then
(G,) per block.

Reproducibility: every host-side random number comes from one keyed
Philox generator per (seed, group, purpose, block) (``keys``); the engine's
noise is keyed by walker id, seed and step. Checkpoints only read the
population (they never rebuild it), and a population rebuilt from a
checkpoint continues bit for bit, so a run resumed from any checkpoint
repeats the uninterrupted run exactly -- also one made without checkpoints
(tested, with kill -9 at random moments).

Per-table keys (``group_keys``, (G,) distinct 32-bit ints): then everything
random a group sees -- initial points, walker ids (key << 32 | the group's
own counter) and so the engine noise, resampling uniforms, recorded walkers
-- is keyed by its key, and a table's run is bit-identical whether it runs
alone or in any batch (tested). Without keys, a group's randomness depends
on its position in the batch.
"""
from .backends import MemoryBackend, NpzBackend
from .driver import DEFAULT_EPS, DEFAULT_HISTORY, LWD
from .estimate import extrapolate_1_over_n, lambda_estimate
from .history import HISTORY_WALKERS
from .resample import Groups, Resampled, Resampler, distinct_per_group, resample
from .state import Result, State

__all__ = ["LWD", "DEFAULT_EPS", "DEFAULT_HISTORY", "MemoryBackend", "NpzBackend", "Groups", "Resampled", "Resampler", "HISTORY_WALKERS",
           "distinct_per_group", "lambda_estimate", "extrapolate_1_over_n", "resample", "Result", "State"]
