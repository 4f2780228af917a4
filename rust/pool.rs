//! The thread pool batches run on.

use crate::error::{Error, Result};
use std::sync::{Arc, Mutex, OnceLock};

/// A rayon pool of `threads` threads, kept for the next call of the same size.
///
/// One pool is kept, the last size asked for: a new size replaces it, and the old pool's
/// threads end once the calls still using it return (a pool per size ever asked for kept
/// 2,000 threads after `threads=2000`). Keyed by process too: a child made by `fork` (a
/// `ProcessPoolExecutor` worker on Linux) inherits the parent's pool without its threads, so
/// it builds its own (and leaks, never drops, the inherited one: its threads do not exist to
/// be joined).
pub fn thread_pool(threads: usize) -> Result<Arc<rayon::ThreadPool>> {
    if threads == 0 {
        return Err(Error::invalid(
            "threads",
            0,
            "an integer >= 1 (or None for all cores)",
        ));
    }
    type Kept = (u32, Option<(usize, Arc<rayon::ThreadPool>)>);
    static POOL: OnceLock<Mutex<Kept>> = OnceLock::new();
    let mut kept = POOL
        .get_or_init(|| Mutex::new((std::process::id(), None)))
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    let pid = std::process::id();
    if kept.0 != pid {
        std::mem::forget(kept.1.take());
        kept.0 = pid;
    }
    if let Some((n, p)) = &kept.1 {
        if *n == threads {
            return Ok(Arc::clone(p));
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("dip-sweep-{i}"))
        .build()
        .map_err(|e| Error::invalid("threads", threads, &format!("a pool that starts ({e})")))?;
    let pool = Arc::new(pool);
    kept.1 = Some((threads, Arc::clone(&pool)));
    Ok(pool)
}
