//! Column blocks, and how the drivers spread them over threads.
//!
//! A block of columns marches through all steps on one thread (its state stays in that core's
//! L2), so a run's parallelism is its number of blocks. Blocks are handed out one at a time from
//! a single queue, widest first: a thread that finishes takes the next block, so all threads
//! stay busy to the end. Block `b`'s result is returned in slot `b` whichever thread ran it,
//! never in the order in which blocks finish.

use crate::error::{CoreError, Result};
use crate::scalar::LANES;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// The row widths, in lanes, that the march is compiled for (see [`crate::stepper::Stepper::march`]).
pub const MARCH_WIDTHS: [usize; 4] = [1, 2, 3, 4];

/// The narrowest compiled row width that holds `lanes` lanes (at most 4).
pub fn compiled_width(lanes: usize) -> usize {
    debug_assert!(lanes <= 4, "no compiled width holds {lanes} lanes");
    MARCH_WIDTHS
        .into_iter()
        .find(|&w| w >= lanes)
        .unwrap_or(MARCH_WIDTHS[MARCH_WIDTHS.len() - 1])
}

/// A block of consecutive columns marched by one thread: columns `first .. first + count`,
/// in `nl` lanes a row (`nl` is one of [`MARCH_WIDTHS`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ColumnBlock {
    pub first: usize,
    pub count: usize,
    pub nl: usize,
}

/// Splits `n_cols` columns into blocks of `block_columns`; the last block gets the narrowest
/// compiled width that holds its columns. The split depends on the sizes only, never on the
/// thread count: drivers that sum over blocks (Monte Carlo) need that for reproducible sums.
pub fn column_blocks(n_cols: usize, block_columns: usize) -> Vec<ColumnBlock> {
    (0..n_cols.div_ceil(block_columns))
        .map(|b| {
            let first = b * block_columns;
            let count = block_columns.min(n_cols - first);
            ColumnBlock {
                first,
                count,
                nl: compiled_width(count.div_ceil(LANES)),
            }
        })
        .collect()
}

/// The blocks of [`column_blocks`] for a run on `threads` threads whose columns do not depend on
/// the block they are marched in (PEM: every column is its own frequency's cos or sin part).
///
/// The full blocks that make whole rounds (a multiple of `threads`) stay. What is left — the
/// full blocks of an unfinished round and the narrower last block — would run with some threads
/// idle; where it is at most two lanes a thread, it is cut into `min(lanes, threads)` near-equal
/// pieces of one or two lanes that run side by side (two lanes on two threads: 1 + 1; three
/// lanes: 2 + 1 on two threads, 1 + 1 + 1 on three or more; 25 blocks of 2 lanes on two threads:
/// 12 each, and the 25th as 1 + 1; 16 blocks of 3 lanes and 2 lanes left: 8 each, and 1 + 1).
/// Per-row costs do not shrink with the width, so a one-lane block costs about 0.6 of a
/// four-lane one and a two-lane block about 0.7 on AVX-512 (`march_cycles` with `NL=1, 2, 4`),
/// a one-lane block about 0.55 of a three-lane one on AVX2: the run ends sooner although it
/// does a little more work. Otherwise the split is that of [`column_blocks`].
pub fn balanced_column_blocks(
    n_cols: usize,
    block_columns: usize,
    threads: usize,
) -> Vec<ColumnBlock> {
    let mut blocks = column_blocks(n_cols, block_columns);
    if threads < 2 {
        return blocks;
    }
    let full = n_cols / block_columns;
    let keep = full - full % threads;
    let tail = keep * block_columns;
    let lanes = (n_cols - tail).div_ceil(LANES);
    if lanes < 2 || lanes > 2 * threads {
        return blocks;
    }
    blocks.truncate(keep);
    let pieces = lanes.min(threads);
    let mut first = tail;
    for p in 0..pieces {
        let width = lanes / pieces + usize::from(p < lanes % pieces);
        let count = (width * LANES).min(n_cols - first);
        blocks.push(ColumnBlock {
            first,
            count,
            nl: compiled_width(width),
        });
        first += count;
    }
    blocks
}

/// Runs `work` on every item on the current rayon pool's threads, each thread taking the next
/// item from one queue in the given order (give the widest blocks first), and returns the
/// results in item order. After an item fails, items not yet started are skipped, and the error
/// of the first failed item (by position) is returned.
pub fn run_queued<I: Send, R: Send>(
    items: Vec<I>,
    work: impl Fn(I) -> Result<R> + Sync,
) -> Result<Vec<R>> {
    let n = items.len();
    let queue: Vec<Mutex<Option<I>>> = items.into_iter().map(|i| Mutex::new(Some(i))).collect();
    let done: Vec<Mutex<Option<Result<R>>>> = (0..n).map(|_| Mutex::new(None)).collect();
    let (next, failed) = (AtomicUsize::new(0), AtomicBool::new(false));
    let worker = || {
        // a panicking item stops the queue too (rayon::scope re-raises the panic afterwards)
        let _stop_on_panic = StopOnPanic(&failed);
        while !failed.load(Ordering::Relaxed) {
            let k = next.fetch_add(1, Ordering::Relaxed);
            // each index is handed out once, so each item is taken once
            let Some(item) = queue.get(k).and_then(|q| take(q)) else {
                break;
            };
            let res = work(item);
            if res.is_err() {
                failed.store(true, Ordering::Relaxed);
            }
            *lock(&done[k]) = Some(res);
        }
    };
    rayon::scope(|s| {
        for _ in 0..rayon::current_num_threads().min(n) {
            s.spawn(|_| worker());
        }
    });
    let mut out = Vec::with_capacity(n);
    for slot in done {
        match slot.into_inner().unwrap_or_else(|e| e.into_inner()) {
            Some(Ok(r)) => out.push(r),
            Some(Err(e)) => return Err(e),
            // items are handed out in order and every started one stores its result, so a
            // skipped item comes after a failed one, whose error was returned above
            None => return Err(CoreError::Internal("a block neither ran nor failed".into())),
        }
    }
    Ok(out)
}

/// Sets the flag when dropped during a panic.
struct StopOnPanic<'a>(&'a AtomicBool);

impl Drop for StopOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.store(true, Ordering::Relaxed);
        }
    }
}

/// Locks a slot; a panic while one was held is reported by `rayon::scope` itself, so a poisoned
/// lock carries nothing worth refusing.
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

fn take<I>(slot: &Mutex<Option<I>>) -> Option<I> {
    lock(slot).take()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every column lies in exactly one block, in order, and fits its block's lanes.
    fn assert_partition(blocks: &[ColumnBlock], n_cols: usize) {
        let mut next = 0;
        for b in blocks {
            assert_eq!(b.first, next);
            assert!(b.count >= 1 && b.count <= b.nl * LANES, "{b:?}");
            assert!(MARCH_WIDTHS.contains(&b.nl), "{b:?}");
            next += b.count;
        }
        assert_eq!(next, n_cols);
    }

    /// Greedy makespan of the blocks on `threads` threads, in the cost model of the docs
    /// (1, 2, 4 lanes cost 0.6, 0.7, 1 on AVX-512; 3 lanes taken between 2 and 4).
    fn makespan(blocks: &[ColumnBlock], threads: usize) -> f64 {
        let mut busy = vec![0.0f64; threads];
        for b in blocks {
            let cost = [0.6, 0.7, 0.85, 1.0][b.nl - 1];
            let t = (0..threads)
                .min_by(|&a, &c| busy[a].total_cmp(&busy[c]))
                .expect("threads >= 1");
            busy[t] += cost;
        }
        busy.into_iter().fold(0.0, f64::max)
    }

    #[test]
    fn balanced_blocks_partition_the_columns_and_never_end_later() {
        // 24: AVX2's PEM blocks
        for block_columns in [8, 16, 24, 32] {
            for n_cols in 1..=300 {
                let plain = column_blocks(n_cols, block_columns);
                assert_partition(&plain, n_cols);
                for threads in 1..=16 {
                    let b = balanced_column_blocks(n_cols, block_columns, threads);
                    assert_partition(&b, n_cols);
                    assert!(makespan(&b, threads) <= makespan(&plain, threads) + 1e-12);
                    // PEM's cos/sin pairs stay together
                    if n_cols % 2 == 0 {
                        assert!(
                            b.iter().all(|x| x.first % 2 == 0 && x.count % 2 == 0),
                            "{b:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_paper_run_on_two_threads_ends_with_two_one_lane_blocks() {
        // 200 frequencies: 400 columns, 12 blocks of 32 and 16 columns left
        let b = balanced_column_blocks(400, 32, 2);
        assert_eq!(b.len(), 14);
        assert_eq!(
            b[12],
            ColumnBlock {
                first: 384,
                count: 8,
                nl: 1
            }
        );
        assert_eq!(
            b[13],
            ColumnBlock {
                first: 392,
                count: 8,
                nl: 1
            }
        );
        assert!(makespan(&b, 2) < makespan(&column_blocks(400, 32), 2) - 0.05);
        // one thread, or more left over than two lanes a thread: the plain split
        assert_eq!(balanced_column_blocks(400, 32, 1), column_blocks(400, 32));
        assert_eq!(balanced_column_blocks(400, 32, 8), column_blocks(400, 32));
    }

    #[test]
    fn an_unfinished_round_of_full_blocks_is_cut_too() {
        // the generic path's PEM blocks of 16 columns: 25 of them for 200 frequencies; on two
        // threads 12 each, and the 25th as two one-lane pieces side by side
        let b = balanced_column_blocks(400, 16, 2);
        assert_eq!(b.len(), 26);
        assert!(b[..24].iter().all(|x| x.nl == 2 && x.count == 16));
        assert_eq!(
            b[24..],
            [
                ColumnBlock {
                    first: 384,
                    count: 8,
                    nl: 1
                },
                ColumnBlock {
                    first: 392,
                    count: 8,
                    nl: 1
                }
            ]
        );
        assert!(makespan(&b, 2) < makespan(&column_blocks(400, 16), 2) - 0.05);
    }

    #[test]
    fn blocks_of_three_lanes_leave_two_one_lane_pieces_of_the_paper_run() {
        // AVX2's PEM blocks of 24 columns: 16 of them for 200 frequencies (8 a thread on two),
        // and the 16 columns left as two one-lane pieces
        let b = balanced_column_blocks(400, 24, 2);
        assert_eq!(b.len(), 18);
        assert!(b[..16].iter().all(|x| x.nl == 3 && x.count == 24));
        assert!(b[16..].iter().all(|x| x.nl == 1 && x.count == 8));
        assert_eq!(b[17].first, 392);
        // a block of 24 columns is marched in 3 lanes, not 4
        assert_eq!(column_blocks(24, 32)[0].nl, 3);
    }

    #[test]
    fn queued_results_come_back_in_item_order_and_the_first_error_wins() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .expect("pool");
        let squares = pool.install(|| run_queued((0..50u64).collect(), |i| Ok(i * i)));
        assert_eq!(
            squares.expect("no failure"),
            (0..50u64).map(|i| i * i).collect::<Vec<_>>()
        );
        let failing = pool.install(|| {
            run_queued((0..50usize).collect(), |i| {
                if i == 7 || i == 9 {
                    Err(CoreError::invalid("item", format!("{i}")))
                } else {
                    Ok(i)
                }
            })
        });
        match failing {
            Err(e) => assert!(e.to_string().contains('7'), "{e}"),
            Ok(_) => panic!("a failed item must fail the run"),
        }
    }

    #[test]
    fn items_after_a_failure_or_a_panic_are_not_started() {
        // one thread: the queue order is the run order
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        let started = AtomicUsize::new(0);
        let res = pool.install(|| {
            run_queued((0..10usize).collect(), |i| {
                started.fetch_add(1, Ordering::Relaxed);
                if i == 3 {
                    Err(CoreError::invalid("item", "3"))
                } else {
                    Ok(i)
                }
            })
        });
        assert!(res.is_err());
        assert_eq!(started.load(Ordering::Relaxed), 4);

        started.store(0, Ordering::Relaxed);
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            pool.install(|| {
                run_queued((0..10usize).collect(), |i| {
                    started.fetch_add(1, Ordering::Relaxed);
                    assert!(i != 2, "item 2 panics");
                    Ok(i)
                })
            })
        }));
        assert!(caught.is_err(), "the panic reaches the caller");
        assert_eq!(started.load(Ordering::Relaxed), 3);
    }
}
