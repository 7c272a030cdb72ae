//! Thread pools for the analyses that spread independent pieces of work over the cores (the 0-1
//! test's random frequencies c, the K–ω sweep's ω points).
//!
//! A pool's threads run at the scheduling priority of the thread that builds it: the explorer's
//! job threads lower their own priority (nice 10) so that the UI and the terminal stay responsive,
//! and the pools they build follow them, while a command-line run keeps its normal priority.

/// Number of threads reported by `std::thread::available_parallelism`, or 1.
pub fn default_threads() -> usize {
    std::thread::available_parallelism()
        .map(std::num::NonZeroUsize::get)
        .unwrap_or(1)
}

/// A rayon pool of `threads` threads (at least 1) at the calling thread's priority (see the
/// module documentation). Fails only when the threads cannot be started.
pub fn pool(threads: usize) -> Result<rayon::ThreadPool, rayon::ThreadPoolBuildError> {
    let nice = current_nice();
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .thread_name(|i| format!("rubscope-pool-{i}"))
        .start_handler(move |_| set_nice(nice))
        .build()
}

/// The calling thread's nice value (on Linux, `getpriority(PRIO_PROCESS, 0)` is per thread).
#[cfg(target_os = "linux")]
fn current_nice() -> Option<libc::c_int> {
    // SAFETY: getpriority only reads its arguments. It may legitimately return −1, so errno is
    // cleared first and checked after.
    unsafe {
        *libc::__errno_location() = 0;
        let nice = libc::getpriority(libc::PRIO_PROCESS, 0);
        (*libc::__errno_location() == 0).then_some(nice)
    }
}

#[cfg(not(target_os = "linux"))]
fn current_nice() -> Option<i32> {
    None
}

/// Give the calling thread the nice value `nice` (a failure, e.g. in a restricted sandbox, only
/// leaves the thread at its inherited priority).
#[cfg(target_os = "linux")]
fn set_nice(nice: Option<libc::c_int>) {
    if let Some(nice) = nice {
        // SAFETY: setpriority only reads its arguments; on Linux, PRIO_PROCESS with who = 0 sets
        // the nice value of the calling thread.
        unsafe {
            libc::setpriority(libc::PRIO_PROCESS, 0, nice);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn set_nice(_: Option<i32>) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(target_os = "linux")]
    fn pool_threads_take_the_priority_of_the_thread_that_builds_the_pool() {
        let seen = std::thread::spawn(|| {
            set_nice(Some(current_nice().unwrap_or(0).max(5)));
            let want = current_nice();
            let pool = pool(2).unwrap();
            let got: Vec<_> = pool.broadcast(|_| current_nice());
            (want, got)
        })
        .join()
        .unwrap();
        assert!(seen.0.is_some());
        assert_eq!(seen.1, vec![seen.0; 2]);
    }
}
