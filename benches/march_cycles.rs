//! Fixed work for counting cycles: one 32-column block of the paper track marched `REPS` times
//! through 256 steps. Run under `perf stat -e cycles:u,instructions:u`
//! (`cargo bench --bench march_cycles -- REPS`): cycles a row-step are robust to other load on a
//! shared machine, where wall times are not. Prints the work done so the counts can be divided.

use pemtrack::newmark::{BlockInput, BlockState, Recorder, Stepper};
use pemtrack::outputs::{OutputRequest, Quantity};
use pemtrack::paper;
use pemtrack::progress::Progress;
use pemtrack::scalar::{Lane, LANES};
use pemtrack::system::CoupledSystem;
use pemtrack::track::Layer;
use std::hint::black_box;
use std::time::Instant;

struct Harmonic;
impl BlockInput for Harmonic {
    fn irregularity(&mut self, n: usize, r: &mut [Lane]) {
        for (i, v) in r.iter_mut().enumerate() {
            *v = [1e-4 * ((n + i) as f64 * 0.01).sin(); LANES];
        }
    }
}
struct Sink;
impl Recorder for Sink {
    fn record(&mut self, _k: usize, values: &[Lane]) {
        black_box(values);
    }
}

fn main() {
    // `cargo bench` passes `--bench`; the first numeric argument is the repetition count
    let reps: usize = std::env::args()
        .filter_map(|a| a.parse().ok())
        .next()
        .unwrap_or(40);
    let steps = 256;
    let sys = CoupledSystem::new(&paper::vehicle(), Some(&paper::track()), &paper::run(steps))
        .expect("paper system");
    let requests = [
        OutputRequest::ContactForce { wheel: 0 },
        OutputRequest::Track {
            layer: Layer::Rail,
            x: 61.875,
            quantity: Quantity::Acceleration,
        },
    ];
    let stepper = Stepper::new(&sys, &requests).expect("stepper");
    let progress = Progress::new();
    let nl = 4;
    let t0 = Instant::now();
    for _ in 0..reps {
        let st = BlockState::zeros(stepper.n_track(), nl);
        stepper
            .march(st, true, &mut Harmonic, &mut Sink, &progress)
            .expect("march");
    }
    let secs = t0.elapsed().as_secs_f64();
    let row_steps = (reps * steps * stepper.n_track()) as f64;
    println!(
        "{reps} marches of {} columns x {steps} steps x {} DOFs: {:.3} s, {:.2} ns a row-step, {:.1} kflop a column-step",
        nl * LANES,
        stepper.n_track(),
        secs,
        secs / row_steps * 1e9,
        stepper.flops_per_column_step() / 1e3
    );
    println!("row_steps={row_steps}");
}
