//! The pyo3 bindings: the only module that knows Python.
//!
//! The model arrives as the Python dataclasses themselves (`Vehicle`, `Track`) and the run as
//! the `RunPlan` that holds its derived quantities; the core's parameter structs are read from
//! them attribute by attribute (`FromPyObject`). Long runs
//! release the GIL, march on a rayon pool in a worker thread, and the calling thread polls for
//! progress and Ctrl-C; a panic in the core becomes a Python `RuntimeError`, never an abort.

use crate::contact::hertz_stiffness;
use crate::error::CoreError;
use crate::layout::TrackLayout;
use crate::monte_carlo::{run_monte_carlo, run_monte_carlo_blocks, McSettings};
use crate::outputs::{OutputRequest, Quantity};
use crate::pem::run_pem;
use crate::progress::Progress;
use crate::stepper::Stepper;
use crate::system::{CoupledSystem, RunParams, Start};
use crate::track::TrackModel;
use crate::unit_slab::{DampingDistribution, RailEnd, TrackParams};
use crate::vehicle::{VehicleLayout, VehicleMatrices, VehicleParams};
use numpy::{Complex64, PyArray1, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{
    PyArithmeticError, PyKeyboardInterrupt, PyMemoryError, PyRuntimeError, PyTypeError,
    PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::mpsc::RecvTimeoutError;
use std::time::Duration;

create_exception!(
    _core,
    NumericalError,
    PyArithmeticError,
    "A numerical breakdown in the core."
);

fn to_py(e: CoreError) -> PyErr {
    let msg = e.to_string();
    match e {
        CoreError::InvalidParameter { .. } => PyValueError::new_err(msg),
        CoreError::NotPositiveDefinite { .. }
        | CoreError::NonFinite { .. }
        | CoreError::Diverged { .. } => NumericalError::new_err(msg),
        CoreError::Cancelled => PyKeyboardInterrupt::new_err(msg),
        CoreError::OutOfMemory { .. } => PyMemoryError::new_err(msg),
        CoreError::Internal(_) => PyRuntimeError::new_err(msg),
    }
}

// ---------------------------------------------------------------------------------------------
// The model, read from the Python dataclasses
//
// The core's parameter structs carry the dataclasses' field names and derive `FromPyObject`
// (feature `python`), so they are read attribute by attribute with no list of keys here. The
// Python side validates every field before a call (naming the user's dotted path); what the
// structs check again are the core's own invariants.
// ---------------------------------------------------------------------------------------------

/// Reads the model section `obj` (`root`: its dotted path, `"track"`) as the core struct `T`.
///
/// A value the derived extraction cannot read is reported under the user's dotted path
/// (`track.rail_pad.stiffness: must be real number, not str`), with the innermost error's type,
/// instead of pyo3's chain of "failed to extract field TrackParams.rail_pad" messages.
fn model<T>(obj: &Bound<'_, PyAny>, root: &str) -> PyResult<T>
where
    T: for<'a, 'py> FromPyObject<'a, 'py, Error = PyErr>,
{
    obj.extract::<T>().map_err(|err| {
        let py = obj.py();
        let (mut path, mut err) = (root.to_string(), err);
        loop {
            let msg = err.value(py).to_string();
            let field = msg
                .strip_prefix("failed to extract field ")
                .and_then(|rest| rest.split('.').nth(1))
                .map(|f| f.trim().to_string());
            match (field, err.cause(py)) {
                (Some(f), Some(cause)) => {
                    path = format!("{path}.{f}");
                    err = cause;
                }
                _ => break,
            }
        }
        let msg = err.value(py).to_string();
        if msg.starts_with(&format!("{path}:")) {
            return err; // the core's own check, already named
        }
        let msg = format!("{path}: {msg}");
        if err.is_instance_of::<PyValueError>(py) {
            PyValueError::new_err(msg)
        } else {
            PyTypeError::new_err(msg)
        }
    })
}

/// A Python string naming one of a core enum's variants. The message carries no path: the
/// caller ([`model`]) puts the field's dotted path in front.
fn choice<T>(
    obj: Borrowed<'_, '_, PyAny>,
    parse: impl FnOnce(&str) -> crate::Result<T>,
) -> PyResult<T> {
    let s: String = obj.extract()?;
    parse(&s).map_err(|e| match e {
        CoreError::InvalidParameter { message, .. } => PyValueError::new_err(message),
        other => to_py(other),
    })
}

/// Attribute `name` of `obj` as `T`, an error named by the dotted `path` (a negative number for
/// an unsigned field is a `ValueError`, not Python's `OverflowError`).
fn attr<T>(obj: &Bound<'_, PyAny>, name: &str, path: &str) -> PyResult<T>
where
    T: for<'a, 'py> FromPyObject<'a, 'py, Error = PyErr>,
{
    let py = obj.py();
    obj.getattr(name)?.extract::<T>().map_err(|e| {
        let msg = format!("{path}: {}", e.value(py));
        if e.is_instance_of::<PyTypeError>(py) {
            PyTypeError::new_err(msg)
        } else {
            PyValueError::new_err(msg)
        }
    })
}

impl<'a, 'py> FromPyObject<'a, 'py> for RailEnd {
    type Error = PyErr;
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        choice(obj, RailEnd::parse)
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for DampingDistribution {
    type Error = PyErr;
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        choice(obj, |s| {
            DampingDistribution::parse("damping_distribution", s)
        })
    }
}

/// An `OutputSpec` (`python/pemtrack/plan.py`): `kind`, `quantity`, `index`, `x`.
impl<'a, 'py> FromPyObject<'a, 'py> for OutputRequest {
    type Error = PyErr;
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let kind: String = obj.getattr("kind")?.extract()?;
        let x: f64 = obj.getattr("x")?.extract()?;
        let index: usize = obj.getattr("index")?.extract()?;
        let quantity = || -> PyResult<Quantity> {
            let q: String = obj.getattr("quantity")?.extract()?;
            Quantity::parse(&q).map_err(to_py)
        };
        let part = || -> PyResult<String> { obj.getattr("part")?.extract() };
        match kind.as_str() {
            "vehicle" => Ok(OutputRequest::Vehicle {
                dof: index,
                quantity: quantity()?,
            }),
            "contact" => Ok(OutputRequest::ContactForce { wheel: index }),
            "layer" => Ok(OutputRequest::Track {
                layer: part()?,
                x,
                quantity: quantity()?,
            }),
            "spring" => Ok(OutputRequest::Spring {
                set: part()?,
                x,
                rate: obj.getattr("quantity")?.extract::<String>()? == "rate",
            }),
            other => Err(PyValueError::new_err(format!(
                "outputs: unknown output kind {other:?}"
            ))),
        }
    }
}

/// The run settings of a `RunPlan` (`python/pemtrack/plan.py`), where every derived quantity
/// (speed in m/s, steps, start position, Hertz stiffness) is worked out once.
impl<'a, 'py> FromPyObject<'a, 'py> for RunParams {
    type Error = PyErr;
    fn extract(plan: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let plan = plan.to_owned();
        let a = plan.getattr("case")?.getattr("analysis")?;
        let start: String = attr(&a, "start", "analysis.start")?;
        let ramp_time: f64 = attr(&a, "ramp_time", "analysis.ramp_time")?;
        // derived quantities are named by the fields they come from
        Ok(RunParams {
            speed: attr(&plan, "speed", "analysis.speed_kmh")?,
            dt: attr(&a, "dt", "analysis.dt")?,
            n_steps: attr(&plan, "n_steps", "analysis.dt")?,
            lead_start: attr(&plan, "lead_start", "analysis.start_clearance")?,
            hertz_stiffness: per_wheel(&plan.getattr("hertz_stiffness")?)
                .map_err(|e| named("contact.g_coefficient", e, plan.py()))?,
            start: Start::parse(&start, ramp_time).map_err(to_py)?,
            output_every: attr(&a, "output_every", "analysis.output_every")?,
            influence_tolerance: attr(&a, "influence_tolerance", "analysis.influence_tolerance")?,
            block_columns: attr(&plan, "block_columns", "block_columns")?,
            // set by the analysis call (`memory_limit`), not by the plan
            setup_memory_limit: f64::INFINITY,
        })
    }
}

/// One value for every wheel (a float) or a value per wheel (a sequence of floats).
fn per_wheel(obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    match obj.extract::<f64>() {
        Ok(x) => Ok(vec![x]),
        Err(_) => obj.extract(),
    }
}

/// `err` under the dotted `path`, its type kept.
fn named(path: &str, err: PyErr, py: Python<'_>) -> PyErr {
    let msg = format!("{path}: {}", err.value(py));
    if err.is_instance_of::<PyTypeError>(py) {
        PyTypeError::new_err(msg)
    } else {
        PyValueError::new_err(msg)
    }
}

/// The vehicle of a case as the core's layout: a car of the paper's type (`pemtrack.Vehicle`),
/// or a train (an object with `cars` and `lead_distances`: each car's leading wheel behind the
/// train's, m).
fn vehicle_layout(vehicle: &Bound<'_, PyAny>) -> PyResult<VehicleLayout> {
    if !vehicle.hasattr("cars")? {
        return model::<VehicleParams>(vehicle, "vehicle")?
            .layout()
            .map_err(to_py);
    }
    let cars: Vec<Bound<'_, PyAny>> = vehicle
        .getattr("cars")?
        .try_iter()?
        .collect::<PyResult<_>>()?;
    let leads: Vec<f64> = attr(vehicle, "lead_distances", "vehicle.gaps")?;
    let layouts = cars
        .iter()
        .enumerate()
        .map(|(k, car)| {
            model::<VehicleParams>(car, &format!("vehicle.cars[{k}]"))?
                .layout()
                .map_err(to_py)
        })
        .collect::<PyResult<Vec<_>>>()?;
    VehicleLayout::train(&layouts, &leads).map_err(to_py)
}

/// The coupled system of a `RunPlan`: its case's vehicle and track (none if rigid), its run.
fn system(plan: &Bound<'_, PyAny>) -> PyResult<CoupledSystem> {
    let case = plan.getattr("case")?;
    let vehicle = vehicle_layout(&case.getattr("vehicle")?)?;
    let track = case.getattr("track")?;
    let track = if track.getattr("rigid")?.extract::<bool>()? {
        None
    } else {
        Some(layout(&track)?)
    };
    let run: RunParams = plan.extract()?;
    CoupledSystem::new(&vehicle, track.as_ref(), &run).map_err(to_py)
}

/// The layout of a track dataclass: the unit slab (`kind` `"unit_slab"`) is laid out by the
/// core from its parameters, every other kind by its own `layout()` method.
fn layout(track: &Bound<'_, PyAny>) -> PyResult<TrackLayout> {
    let kind: String = attr(track, "kind", "track.kind")?;
    let layout = if kind == "unit_slab" {
        model::<TrackParams>(track, "track")?.layout()
    } else {
        let described: TrackLayout = model(&track.call_method0("layout")?, "track")?;
        described.validate().map(|_| described)
    };
    layout.map_err(to_py)
}

/// What every run takes: the system, the output requests, frequencies and amplitudes.
type RunInputs = (CoupledSystem, Vec<OutputRequest>, Vec<f64>, Vec<f64>);

/// What a run needs: the plan's system (its set-up limited to `setup_memory_limit` bytes), the
/// output requests, the frequencies and amplitudes.
fn run_inputs(
    plan: &Bound<'_, PyAny>,
    omegas: &PyReadonlyArray1<f64>,
    amplitudes: &PyReadonlyArray1<f64>,
    setup_memory_limit: f64,
) -> PyResult<RunInputs> {
    let mut sys = system(plan)?;
    sys.run.setup_memory_limit = setup_memory_limit;
    Ok((
        sys,
        plan.getattr("outputs")?.extract()?,
        vec_of(omegas, "omegas")?,
        vec_of(amplitudes, "amplitudes")?,
    ))
}

fn vec_of(a: &PyReadonlyArray1<f64>, name: &str) -> PyResult<Vec<f64>> {
    Ok(a.as_slice()
        .map_err(|_| PyTypeError::new_err(format!("{name}: need a contiguous float64 array")))?
        .to_vec())
}

/// Runs `work` on a rayon pool of `threads` threads (0: rayon's default, which honours
/// `RAYON_NUM_THREADS`) in a worker thread with the GIL released, while this thread reports
/// progress to `callback(done, total)` and turns Ctrl-C into cancellation.
fn run_detached<T: Send>(
    py: Python<'_>,
    threads: usize,
    callback: Option<Py<PyAny>>,
    work: impl FnOnce(&Progress) -> crate::Result<T> + Send,
) -> PyResult<T> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start threads: {e}")))?;
    let progress = Progress::new();
    let mut interrupt: Option<PyErr> = None;
    let mut reported = (u64::MAX, u64::MAX);
    let result = py.detach(|| {
        std::thread::scope(|scope| {
            // the worker's end (its sender dropped, whether it returns or panics) wakes this
            // thread at once: a sleep between polls would add up to a poll interval to every run
            let (done_tx, done_rx) = std::sync::mpsc::channel::<()>();
            let (pool, progress) = (&pool, &progress);
            let handle = scope.spawn(move || {
                let _done = done_tx;
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    pool.install(|| work(progress))
                }))
                .unwrap_or_else(|panic| {
                    let what = panic
                        .downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| panic.downcast_ref::<String>().cloned())
                        .unwrap_or_else(|| "unknown panic".into());
                    Err(CoreError::Internal(what))
                })
            });
            while let Err(RecvTimeoutError::Timeout) =
                done_rx.recv_timeout(Duration::from_millis(50))
            {
                Python::attach(|py| {
                    if interrupt.is_some() {
                        return;
                    }
                    if let Err(e) = py.check_signals() {
                        interrupt = Some(e);
                        progress.cancel();
                        return;
                    }
                    if let Some(cb) = &callback {
                        let now = progress.get();
                        if now != reported {
                            reported = now;
                            if let Err(e) = cb.call1(py, now) {
                                interrupt = Some(e);
                                progress.cancel();
                            }
                        }
                    }
                });
            }
            handle
                .join()
                .unwrap_or_else(|_| Err(CoreError::Internal("worker thread died".into())))
        })
    });
    if let Some(e) = interrupt {
        return Err(e);
    }
    if let Some(cb) = &callback {
        // the last call always says done == total, exactly once
        let (_, total) = progress.get();
        if result.is_ok() && reported != (total, total) {
            cb.call1(py, (total, total))?;
        }
    }
    result.map_err(to_py)
}

/// Linearised Hertz stiffness `3/(2G) P0^(1/3)`, `G = g_coefficient · R^g_exponent`, N/m.
#[pyfunction]
fn hertz_contact_stiffness(
    static_wheel_load: f64,
    wheel_radius: f64,
    g_coefficient: f64,
    g_exponent: f64,
) -> PyResult<f64> {
    hertz_stiffness(static_wheel_load, wheel_radius, g_coefficient, g_exponent).map_err(to_py)
}

/// Half-car `(M, C, K)` of a vehicle or train, each flat row-major `n × n` (10 a car).
#[pyfunction]
fn vehicle_matrices<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyAny>,
) -> PyResult<Vec<Bound<'py, PyArray1<f64>>>> {
    let vm = VehicleMatrices::new(&vehicle_layout(vehicle)?).map_err(to_py)?;
    Ok([vm.mass, vm.damping, vm.stiffness]
        .into_iter()
        .map(|m| PyArray1::from_vec(py, m.a))
        .collect())
}

/// Natural frequencies (Hz) on a rigid track with contact springs `contact_stiffness` (N/m).
#[pyfunction]
fn vehicle_natural_frequencies<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyAny>,
    contact_stiffness: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let vm = VehicleMatrices::new(&vehicle_layout(vehicle)?).map_err(to_py)?;
    Ok(PyArray1::from_vec(
        py,
        vm.natural_frequencies(contact_stiffness).map_err(to_py)?,
    ))
}

/// The assembled track: dense `mass`, `damping`, `stiffness` (flat), DOF tables and bandwidth.
#[pyfunction]
fn track_matrices<'py>(py: Python<'py>, track: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let t = TrackModel::new(&layout(track)?).map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("n", t.n_dof())?;
    d.set_item("kd", t.stiffness.kd())?;
    d.set_item("mass", PyArray1::from_vec(py, t.mass.to_dense()))?;
    d.set_item("damping", PyArray1::from_vec(py, t.damping.to_dense()))?;
    d.set_item("stiffness", PyArray1::from_vec(py, t.stiffness.to_dense()))?;
    d.set_item("dof_x", PyArray1::from_vec(py, t.dof_x.clone()))?;
    d.set_item("dof_layer", PyArray1::from_vec(py, t.dof_layer.clone()))?;
    d.set_item("dof_kind", PyArray1::from_vec(py, t.dof_kind.clone()))?;
    d.set_item("dof_line", PyArray1::from_vec(py, t.dof_line.clone()))?;
    d.set_item(
        "constrained",
        PyArray1::from_vec(py, t.constrained.iter().map(|&c| c as u8).collect()),
    )?;
    d.set_item("rail_nodes", PyArray1::from_vec(py, t.rail_nodes()))?;
    let layers: Vec<&str> = t.layout.layers.iter().map(|l| l.name()).collect();
    d.set_item("layers", layers)?;
    d.set_item("springs", t.layout.spring_names())?;
    Ok(d)
}

/// The mesh of `track` before it is built: pads a slab, DOFs, shortest rail and slab elements.
#[pyfunction]
fn mesh_estimate<'py>(py: Python<'py>, track: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let e = model::<TrackParams>(track, "track")?.mesh_estimate();
    let d = PyDict::new(py);
    d.set_item("pads_per_slab", e.pads_per_slab)?;
    d.set_item("dofs", e.dofs)?;
    d.set_item("shortest_rail_element", e.shortest_rail_element)?;
    d.set_item("shortest_slab_element", e.shortest_slab_element)?;
    Ok(d)
}

/// Degrees of freedom of a `TrackLayout`'s mesh, estimated before anything is built.
#[pyfunction]
fn layout_dof_estimate(layout: &Bound<'_, PyAny>) -> PyResult<f64> {
    Ok(model::<TrackLayout>(layout, "track")?.dof_estimate())
}

/// Point receptance of the rail at `x` (m), complex (m/N), at each angular frequency (rad/s).
#[pyfunction]
fn receptance<'py>(
    py: Python<'py>,
    track: &Bound<'py, PyAny>,
    x: f64,
    omegas: PyReadonlyArray1<f64>,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let t = TrackModel::new(&layout(track)?).map_err(to_py)?;
    let w = vec_of(&omegas, "omegas")?;
    let r = py
        .detach(|| crate::receptance::point_receptance(&t, x, &w))
        .map_err(to_py)?;
    Ok(PyArray1::from_vec(py, r))
}

/// Size and cost figures of a system: track DOFs, bandwidth, steps, flops a column-step.
#[pyfunction]
fn system_info<'py>(py: Python<'py>, plan: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let sys = system(plan)?;
    let stepper = Stepper::new(&sys, &[], &Progress::new()).map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("n_track_dof", sys.n_track())?;
    d.set_item("kd", sys.track.as_ref().map_or(0, |t| t.stiffness.kd()))?;
    d.set_item("n_steps", sys.run.n_steps)?;
    d.set_item("n_output_times", sys.n_output_times())?;
    d.set_item("flops_per_column_step", stepper.flops_per_column_step())?;
    d.set_item("mean_influence_length", stepper.mean_influence_length())?;
    // the set-up's memory: what a run's memory_limit must leave after its results. The table's
    // is an estimate; a run builds it only where it marches more blocks than it has threads and
    // the table fits both what the limit leaves and coupling::MAX_TABLE_BYTES
    d.set_item("influence_bytes", stepper.influence_bytes())?;
    d.set_item(
        "coupling_table_bytes",
        stepper.coupling_table_estimate().map_err(to_py)?,
    )?;
    Ok(d)
}

/// PEM: complex pseudo responses, flat `[frequency][output][time]`.
#[pyfunction]
#[pyo3(signature = (plan, omegas, amplitudes, threads=0, progress=None, setup_memory_limit=f64::INFINITY))]
fn pem<'py>(
    py: Python<'py>,
    plan: &Bound<'py, PyAny>,
    omegas: PyReadonlyArray1<f64>,
    amplitudes: PyReadonlyArray1<f64>,
    threads: usize,
    progress: Option<Py<PyAny>>,
    setup_memory_limit: f64,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let (sys, req, w, a) = run_inputs(plan, &omegas, &amplitudes, setup_memory_limit)?;
    let res = run_detached(py, threads, progress, |p| run_pem(&sys, &req, &w, &a, p))?;
    Ok(PyArray1::from_vec(py, res.data))
}

/// Monte Carlo: dict with `sum`, `sum_sq` (`[time][output]`), `samples`
/// (`[kept][time][sample]`), `exceed_steps` (per sample), `exceed_per_step`.
#[pyfunction]
#[pyo3(signature = (plan, omegas, amplitudes, n_samples, seed, keep, contact_limit, threads=0, progress=None, setup_memory_limit=f64::INFINITY))]
#[allow(clippy::too_many_arguments)]
fn monte_carlo<'py>(
    py: Python<'py>,
    plan: &Bound<'py, PyAny>,
    omegas: PyReadonlyArray1<f64>,
    amplitudes: PyReadonlyArray1<f64>,
    n_samples: usize,
    seed: u64,
    keep: Vec<usize>,
    contact_limit: Vec<f64>,
    threads: usize,
    progress: Option<Py<PyAny>>,
    setup_memory_limit: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (sys, req, w, a) = run_inputs(plan, &omegas, &amplitudes, setup_memory_limit)?;
    let settings = McSettings {
        n_samples,
        first_sample: 0,
        seed,
        keep,
        contact_limit,
    };
    let res = run_detached(py, threads, progress, |p| {
        run_monte_carlo(&sys, &req, &w, &a, &settings, p)
    })?;
    ensemble_dict(
        py,
        res.sum,
        res.sum_sq,
        res.samples,
        res.exceed_steps,
        res.exceed_per_step,
    )
}

/// Monte Carlo of samples `first_sample .. first_sample + n_samples` of an ensemble
/// (`first_sample` a multiple of the plan's block width): a list of the dicts of
/// [`monte_carlo`], one a block of samples, in block order, each over its own samples.
#[pyfunction]
#[pyo3(signature = (plan, omegas, amplitudes, first_sample, n_samples, seed, keep, contact_limit, threads=0, progress=None, setup_memory_limit=f64::INFINITY))]
#[allow(clippy::too_many_arguments)]
fn monte_carlo_blocks<'py>(
    py: Python<'py>,
    plan: &Bound<'py, PyAny>,
    omegas: PyReadonlyArray1<f64>,
    amplitudes: PyReadonlyArray1<f64>,
    first_sample: usize,
    n_samples: usize,
    seed: u64,
    keep: Vec<usize>,
    contact_limit: Vec<f64>,
    threads: usize,
    progress: Option<Py<PyAny>>,
    setup_memory_limit: f64,
) -> PyResult<Bound<'py, PyList>> {
    let (sys, req, w, a) = run_inputs(plan, &omegas, &amplitudes, setup_memory_limit)?;
    let settings = McSettings {
        n_samples,
        first_sample,
        seed,
        keep,
        contact_limit,
    };
    let blocks = run_detached(py, threads, progress, |p| {
        run_monte_carlo_blocks(&sys, &req, &w, &a, &settings, p)
    })?;
    let list = PyList::empty(py);
    for b in blocks {
        list.append(ensemble_dict(
            py,
            b.sum,
            b.sum_sq,
            b.samples,
            b.exceed_steps,
            b.exceed_per_step,
        )?)?;
    }
    Ok(list)
}

fn ensemble_dict<'py>(
    py: Python<'py>,
    sum: Vec<f64>,
    sum_sq: Vec<f64>,
    samples: Vec<f64>,
    exceed_steps: Vec<u32>,
    exceed_per_step: Vec<u32>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("sum", PyArray1::from_vec(py, sum))?;
    d.set_item("sum_sq", PyArray1::from_vec(py, sum_sq))?;
    d.set_item("samples", PyArray1::from_vec(py, samples))?;
    d.set_item("exceed_steps", PyArray1::from_vec(py, exceed_steps))?;
    d.set_item("exceed_per_step", PyArray1::from_vec(py, exceed_per_step))?;
    Ok(d)
}

/// Whether the Rust benches' paper case (`rust/paper.rs`) equals a `RunPlan` of the Python
/// model's defaults: `(vehicle, track, run)`, each compared field by field.
#[pyfunction]
fn _paper_defaults_match(plan: &Bound<'_, PyAny>) -> PyResult<(bool, bool, bool)> {
    let case = plan.getattr("case")?;
    let vehicle: VehicleParams = model(&case.getattr("vehicle")?, "vehicle")?;
    let track: TrackParams = model(&case.getattr("track")?, "track")?;
    let run: RunParams = plan.extract()?;
    Ok((
        vehicle == crate::paper::vehicle(),
        track == crate::paper::track(),
        run == crate::paper::run(crate::paper::N_STEPS),
    ))
}

/// What this build of the core is and runs on: `version`, `simd` (the march's instruction-set
/// path), `simd_supported` (the paths this CPU can run), `threads` (rayon's default pool size,
/// which `RAYON_NUM_THREADS` sets), `target` (the architecture compiled for).
#[pyfunction]
fn build_info<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    use crate::simd::SimdPath;
    let d = PyDict::new(py);
    d.set_item("version", env!("CARGO_PKG_VERSION"))?;
    let path = crate::simd::selected().map_err(to_py)?;
    d.set_item("simd", path.name())?;
    // the columns of a block the march is fastest with on this path (PEM's block width)
    d.set_item("march_columns", crate::scalar::LANES * path.march_lanes())?;
    let supported: Vec<&str> = SimdPath::ALL
        .into_iter()
        .filter(|p| p.supported())
        .map(|p| p.name())
        .collect();
    d.set_item("simd_supported", supported)?;
    d.set_item("threads", rayon::current_num_threads())?;
    d.set_item("target", std::env::consts::ARCH)?;
    Ok(d)
}

/// The columns of a PEM block on the selected path: `block_columns`, or fewer where the path
/// marches narrower rows faster (the core's own rule, for a run split into tasks by Python).
#[pyfunction]
fn march_columns(block_columns: usize) -> PyResult<usize> {
    crate::simd::march_columns(block_columns).map_err(to_py)
}

/// Raises a panic inside the core (to test that it arrives as an exception, not an abort).
#[pyfunction]
#[pyo3(signature = (threads=1))]
fn _panic_for_test(py: Python<'_>, threads: usize) -> PyResult<()> {
    run_detached(py, threads, None, |_| -> crate::Result<()> {
        panic!("deliberate test panic")
    })
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // a PEMTRACK_SIMD the CPU cannot run is refused when the module loads, not mid-run
    crate::simd::selected().map_err(to_py)?;
    m.add("NumericalError", m.py().get_type::<NumericalError>())?;
    m.add("LANES", crate::scalar::LANES)?;
    m.add("MAX_OMEGA_DT", crate::harmonic::MAX_OMEGA_DT)?;
    m.add("MAX_TRACK_DOF", crate::layout::MAX_TRACK_DOF)?;
    m.add_function(wrap_pyfunction!(hertz_contact_stiffness, m)?)?;
    m.add_function(wrap_pyfunction!(vehicle_matrices, m)?)?;
    m.add_function(wrap_pyfunction!(vehicle_natural_frequencies, m)?)?;
    m.add_function(wrap_pyfunction!(track_matrices, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_estimate, m)?)?;
    m.add_function(wrap_pyfunction!(layout_dof_estimate, m)?)?;
    m.add_function(wrap_pyfunction!(receptance, m)?)?;
    m.add_function(wrap_pyfunction!(system_info, m)?)?;
    m.add_function(wrap_pyfunction!(pem, m)?)?;
    m.add_function(wrap_pyfunction!(monte_carlo, m)?)?;
    m.add_function(wrap_pyfunction!(monte_carlo_blocks, m)?)?;
    m.add_function(wrap_pyfunction!(build_info, m)?)?;
    m.add_function(wrap_pyfunction!(march_columns, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add_function(wrap_pyfunction!(_paper_defaults_match, m)?)?;
    Ok(())
}
