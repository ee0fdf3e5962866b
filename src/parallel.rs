//! Work split over the machine's cores: rayon's pool (long-lived threads, so a split costs no
//! thread start), and scoped threads for the few jobs that run beside the decoder for a whole
//! pass; panics passed on. (The figures have their own two threads: `report::figures::painters`.)

/// The result of a scoped thread, its panic resumed on the joining thread.
pub fn joined<T>(handle: std::thread::ScopedJoinHandle<'_, T>) -> T {
    handle
        .join()
        .unwrap_or_else(|p| std::panic::resume_unwind(p))
}

/// `f` over `0..n`, split in two halves run side by side (on rayon's pool) when there are at
/// least `min_n` items, and their results joined in order: what `f(0..n)` gives on one thread,
/// when `f` maps each item on its own.
pub fn in_two_halves<T: Send>(
    n: usize,
    min_n: usize,
    f: impl Fn(std::ops::Range<usize>) -> Vec<T> + Sync,
) -> Vec<T> {
    if n < min_n.max(2) {
        return f(0..n);
    }
    let middle = n / 2;
    let (mut all, second) = rayon::join(|| f(0..middle), || f(middle..n));
    all.extend(second);
    all
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_halves_give_what_one_thread_gives() {
        let square = |r: std::ops::Range<usize>| r.map(|i| i * i).collect::<Vec<_>>();
        for n in [0, 1, 2, 3, 10, 201] {
            assert_eq!(in_two_halves(n, 2, square), square(0..n));
            assert_eq!(in_two_halves(n, 1000, square), square(0..n));
        }
    }
}
