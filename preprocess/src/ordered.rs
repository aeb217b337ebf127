//! Work on many items in parallel with the results taken in input order: a bounded window of
//! items is in flight on a thread pool while the calling thread consumes finished results one
//! after another (for mvprep: episodes are read and compressed on the pool while the calling
//! thread writes the shards, so the output does not depend on the number of threads).

use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::mpsc;

/// Calls `sink(i, work(&items[i]))` for every item in order. With `pool` the work runs on its
/// threads, at most `window` items ahead of the sink; without, everything runs on the calling
/// thread. The first error of `sink` stops the run (the items in flight still finish). A panic
/// in `work` is resumed on the calling thread.
pub fn for_each_in_order<T, R, E>(
    pool: Option<&rayon::ThreadPool>,
    window: usize,
    items: &[T],
    work: impl Fn(&T) -> R + Sync,
    mut sink: impl FnMut(usize, R) -> Result<(), E>,
) -> Result<(), E>
where
    T: Sync,
    R: Send,
{
    let Some(pool) = pool else {
        for (i, item) in items.iter().enumerate() {
            sink(i, work(item))?;
        }
        return Ok(());
    };
    let window = window.max(1);
    // At most `window` results are ever unreceived, so no sender waits.
    let (tx, rx) = mpsc::sync_channel(window);
    let work = &work;
    pool.in_place_scope(|scope| {
        let spawn = |i: usize| {
            let tx = tx.clone();
            scope.spawn(move |_| {
                let result = catch_unwind(AssertUnwindSafe(|| work(&items[i])));
                // The receiver is gone only when the sink failed: the result is not wanted.
                let _ = tx.send((i, result));
            });
        };
        let mut spawned = items.len().min(window);
        (0..spawned).for_each(spawn);
        let mut done = BTreeMap::new();
        for next in 0..items.len() {
            let result = loop {
                if let Some(r) = done.remove(&next) {
                    break r;
                }
                let (i, r) = rx.recv().expect("every spawned item sends its result");
                done.insert(i, r);
            };
            if spawned < items.len() {
                spawn(spawned);
                spawned += 1;
            }
            match result {
                Ok(r) => sink(next, r)?,
                Err(panic) => resume_unwind(panic),
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

    #[test]
    fn results_arrive_in_input_order_with_a_bounded_window() {
        let items: Vec<u64> = (0..40).collect();
        for threads in [1, 2, 3] {
            let p = pool(threads);
            let in_flight = AtomicUsize::new(0);
            let most = AtomicUsize::new(0);
            let mut seen = Vec::new();
            for_each_in_order(
                Some(&p),
                4,
                &items,
                |&x| {
                    let now = in_flight.fetch_add(1, Ordering::SeqCst) + 1;
                    most.fetch_max(now, Ordering::SeqCst);
                    // Later items finish first.
                    std::thread::sleep(std::time::Duration::from_micros(200 * (40 - x)));
                    in_flight.fetch_sub(1, Ordering::SeqCst);
                    x * x
                },
                |i, r| {
                    seen.push((i, r));
                    Ok::<(), ()>(())
                },
            )
            .unwrap();
            let expected: Vec<(usize, u64)> = (0..40).map(|i| (i as usize, i * i)).collect();
            assert_eq!(seen, expected, "{threads} threads");
            assert!(most.load(Ordering::SeqCst) <= 4.min(threads));
        }
        let mut serial = Vec::new();
        for_each_in_order(
            None,
            4,
            &items,
            |&x| x + 1,
            |i, r| {
                serial.push((i, r));
                Ok::<(), ()>(())
            },
        )
        .unwrap();
        assert_eq!(serial[39], (39, 40));
    }

    #[test]
    fn the_sinks_error_stops_the_run_and_a_panic_reaches_the_caller() {
        let items: Vec<u32> = (0..100).collect();
        let p = pool(2);
        let mut taken = 0;
        let stopped = for_each_in_order(
            Some(&p),
            3,
            &items,
            |&x| x,
            |i, _| {
                taken += 1;
                if i == 5 {
                    Err(format!("full disk at {i}"))
                } else {
                    Ok(())
                }
            },
        );
        assert_eq!(stopped, Err("full disk at 5".to_owned()));
        assert_eq!(taken, 6);
        let panicked = catch_unwind(AssertUnwindSafe(|| {
            for_each_in_order(
                Some(&p),
                3,
                &items,
                |&x| assert!(x != 7, "item 7"),
                |_, _| Ok::<(), ()>(()),
            )
        }));
        assert!(panicked.is_err());
    }
}
