//! The thread pools steppers and ensembles run on.

use std::sync::Arc;

/// A rayon pool of exactly `threads` workers (`0` means all cores).
pub fn pool(threads: usize) -> Result<Arc<rayon::ThreadPool>, rayon::ThreadPoolBuildError> {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().map(Arc::new)
}
