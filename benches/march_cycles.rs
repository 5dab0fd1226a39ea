//! Fixed work for A/B comparisons of the kernel: one block of the paper track (`NL=` lanes of 8
//! columns from the environment; default 4, i.e. 32 columns) marched `REPS` times through 256
//! steps (`cargo bench --bench march_cycles -- REPS`); `N_SLABS=` sets the track's slab count
//! (20, the paper's, by default), e.g. to see whether the state's size in the cache matters.
//! Prints the median and the fastest march in ns a row-step (one track DOF, one step, all the
//! block's columns): other load on a shared machine only ever adds time, so the fastest march is
//! the kernel's own speed. Under
//! `perf stat -e cycles:u,instructions:u` (where the machine has counters) the printed work
//! divides the counts.

mod common;

use common::{Harmonic, Sink};
use pemtrack::block::BlockState;
use pemtrack::outputs::{OutputRequest, Quantity};
use pemtrack::paper;
use pemtrack::progress::Progress;
use pemtrack::scalar::LANES;
use pemtrack::stepper::Stepper;
use pemtrack::system::CoupledSystem;
use std::time::Instant;

fn main() {
    // `cargo bench` passes `--bench`; the first numeric argument is the repetition count
    let reps: usize = std::env::args()
        .filter_map(|a| a.parse().ok())
        .next()
        .unwrap_or(40);
    let steps = 256;
    let n_slabs: Option<usize> = std::env::var("N_SLABS").ok().and_then(|v| v.parse().ok());
    let sys = CoupledSystem::new(
        &paper::vehicle().layout().unwrap(),
        Some(&{
            let mut t = paper::track();
            if let Some(n) = n_slabs {
                t.n_slabs = n;
            }
            t.layout().expect("track")
        }),
        &paper::run(steps),
    )
    .expect("paper system");
    let requests = [
        OutputRequest::ContactForce { wheel: 0 },
        OutputRequest::Track {
            layer: "rail".into(),
            // the paper's observation point where the track reaches it
            x: if n_slabs.is_none_or(|n| n >= 13) {
                61.875
            } else {
                10.3125
            },
            quantity: Quantity::Acceleration,
        },
    ];
    let mut stepper = Stepper::new(&sys, &requests, &Progress::new()).expect("stepper");
    // a run marches many blocks (here: the same one again and again) from one table of the
    // steps' contact coupling
    stepper
        .tabulate_couplings(&Progress::new())
        .expect("coupling table");
    let progress = Progress::new();
    let nl: usize = std::env::var("NL")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(4);
    let t0 = Instant::now();
    let mut times: Vec<f64> = (0..reps)
        .map(|_| {
            let st = BlockState::zeros(stepper.n_vehicle(), stepper.n_track(), nl);
            let t = Instant::now();
            stepper
                .march(st, true, &mut Harmonic, &mut Sink, &progress)
                .expect("march");
            t.elapsed().as_secs_f64()
        })
        .collect();
    let secs = t0.elapsed().as_secs_f64();
    times.sort_by(f64::total_cmp);
    let per_row_step = |t: f64| t / (steps * stepper.n_track()) as f64 * 1e9;
    let (fastest, median) = (per_row_step(times[0]), per_row_step(times[reps / 2]));
    let flops = stepper.flops_per_column_step();
    // other load on a shared machine only ever adds time: the fastest march is the kernel's
    println!(
        "{reps} marches of {} columns x {steps} steps x {} DOFs: {secs:.3} s, {median:.2} ns a row-step median, fastest march {fastest:.2} ns a row-step = {:.1} GFLOP/s, {:.1} kflop a column-step",
        nl * LANES,
        stepper.n_track(),
        flops * (nl * LANES) as f64 / stepper.n_track() as f64 / fastest,
        flops / 1e3
    );
    println!("row_steps={}", reps * steps * stepper.n_track());
    println!(
        "set-up memory: influence vectors {:.2} MB, the steps' coupling table {:.1} kB a step",
        stepper.influence_bytes() as f64 / 1e6,
        stepper.coupling_table_bytes() as f64 / steps as f64 / 1e3
    );
}
