use rayon::prelude::*;
use std::ops::Range;

/// Runs `trial` for every trial number of `trials` on the current rayon pool
/// and returns the results in trial order.
///
/// Each trial draws from its own seeds and shares nothing mutable with the
/// others, so the results are bit-identical for any number of threads; to fix
/// the thread count, call this inside `rayon::ThreadPool::install`.
pub fn run_trials<T, F>(trials: Range<u64>, trial: F) -> Vec<T>
where
    T: Send,
    F: Fn(u64) -> T + Sync + Send,
{
    trials.into_par_iter().map(trial).collect()
}

/// Threads of the current rayon pool, for callers that size batches of
/// [`run_trials`] by it (the results never depend on it).
pub fn current_threads() -> usize {
    rayon::current_num_threads()
}
